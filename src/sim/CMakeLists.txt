# In-process closed loop: the core against the SUNDIALS plant (no processes, no LCM).
add_library(bldc_sim scenario.cpp identification_trial.cpp tracking_trial.cpp)
add_library(bldc::sim ALIAS bldc_sim)
target_include_directories(bldc_sim PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_sim PUBLIC bldc::core bldc::plant bldc::report PRIVATE bldc_warnings)

add_executable(bldc-sim bldc_sim_main.cpp)
# bldc::plant_app: bldc-plant's translation of the configuration into a plant, so that the
# in-process run builds exactly the plant the emulator process would.
target_link_libraries(bldc-sim PRIVATE bldc::sim bldc::config bldc::plant_app CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)

# The identification benchmark (scripts/bench identify): not installed.
add_executable(bldc-identify-bench identify_bench_main.cpp)
target_link_libraries(bldc-identify-bench PRIVATE bldc::sim bldc::config CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)

# The tracking benchmark (scripts/bench track): the on-line estimator while the motor changes;
# not installed.
add_executable(bldc-track-bench track_bench_main.cpp)
target_link_libraries(bldc-track-bench PRIVATE bldc::sim bldc::config CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)
