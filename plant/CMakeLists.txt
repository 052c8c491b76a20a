# SUNDIALS plant: the motor model of bldc::core integrated by CVODE (or ARKODE ERKStep), plus
# load and noise.
# Depends on core, never the other way.
add_library(bldc_plant
  src/arkode_integrator.cpp
  src/cvode_integrator.cpp
  src/integrator_checks.cpp
  src/load_profile.cpp
  src/motor_ode.cpp
  src/motor_plant.cpp
  src/noise_model.cpp
)
add_library(bldc::plant ALIAS bldc_plant)
target_include_directories(bldc_plant PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_plant
  PUBLIC
    bldc::core
    SUNDIALS::cvode_shared
    SUNDIALS::arkode_shared
    SUNDIALS::nvecserial_shared
    SUNDIALS::sunlinsoldense_shared
    SUNDIALS::sunmatrixdense_shared
  PRIVATE
    bldc_warnings)
target_compile_features(bldc_plant PUBLIC cxx_std_20)

add_subdirectory(app)  # bldc-plant, the emulator process
