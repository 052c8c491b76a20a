# Offline replay of the identification stage of a recorded log: the replay itself (core only)
# and the log reader (LCM's LogFile), and the bldc-replay program.
add_library(bldc_replay identification_log.cpp replay_identification.cpp)
add_library(bldc::replay ALIAS bldc_replay)
target_include_directories(bldc_replay PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(bldc_replay PUBLIC bldc::core PRIVATE bldc::lcm_runtime fmt::fmt bldc_warnings)

add_executable(bldc-replay bldc_replay_main.cpp)
target_link_libraries(bldc-replay PRIVATE bldc::replay bldc::config CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)
