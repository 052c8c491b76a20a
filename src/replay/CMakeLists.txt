# Offline replays of a recorded log: of the identification stage (the identifiers) and of a
# control stage (the on-line estimator); the replays themselves (core only), the log readers
# (LCM's LogFile), and the bldc-replay program.
add_library(bldc_replay identification_log.cpp control_log.cpp log_events.cpp
            replay_identification.cpp replay_online.cpp)
add_library(bldc::replay ALIAS bldc_replay)
target_include_directories(bldc_replay PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(bldc_replay PUBLIC bldc::core PRIVATE bldc::lcm_runtime fmt::fmt bldc_warnings)

add_executable(bldc-replay bldc_replay_main.cpp)
target_link_libraries(bldc-replay PRIVATE bldc::replay bldc::config CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)
