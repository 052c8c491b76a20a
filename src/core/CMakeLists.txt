# Pure core: the model, the algebraic identifiers and the GPI cascade.
# Eigen and the standard library only: no LCM, SUNDIALS, sockets or threads.
add_library(bldc_core
  phase_profiles.cpp
  motor_params.cpp
  motor_model.cpp
  electrical_identifier.cpp
  mechanical_identifier.cpp
  excitation.cpp
  reference.cpp
  gpi_gains.cpp
  speed_pll.cpp
  velocity_gpi.cpp
  current_gpi.cpp
  actuation_predictor.cpp
  identified_params.cpp
  drive_state.cpp
  control_core.cpp
  drive_state_machine.cpp
  fault.cpp
  output_error_fit.cpp
  refiner.cpp
  parameter_schedule.cpp
  winding_temperature.cpp
  online_estimator.cpp
)
add_library(bldc::core ALIAS bldc_core)
target_include_directories(bldc_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# BUILD_INTERFACE: a static library's private links are exported too; the warning flags are ours.
target_link_libraries(bldc_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:bldc_warnings>)
target_compile_features(bldc_core PUBLIC cxx_std_20)
