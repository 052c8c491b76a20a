# bldc-drive, the drive server: the control thread, the publisher thread, command validation.
add_library(bldc_drive_server
  command_validation.cpp
  drive_server.cpp
  telemetry_publisher.cpp
)
add_library(bldc::drive_server ALIAS bldc_drive_server)
target_include_directories(bldc_drive_server PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(bldc_drive_server
  PUBLIC bldc::core bldc::drivers bldc::rt bldc::report bldc::lcm_runtime
  PRIVATE fmt::fmt bldc_warnings)

add_executable(bldc-drive bldc_drive_main.cpp)
target_link_libraries(bldc-drive PRIVATE bldc::drive_server bldc::config CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)
