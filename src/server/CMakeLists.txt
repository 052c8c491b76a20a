# Command validation on its own (core types, LCM message types, no LCM runtime): the drive
# server's publisher thread uses it, and the fuzz target test/fuzz/drive_command_fuzz links it
# without the rest of the server.
add_library(bldc_command_validation command_validation.cpp)
add_library(bldc::command_validation ALIAS bldc_command_validation)
target_include_directories(bldc_command_validation PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(bldc_command_validation
  PUBLIC bldc::core bldc::lcm_types PRIVATE fmt::fmt bldc_warnings)

# bldc-drive, the drive server: the control thread, and the publisher thread composed of the
# telemetry encoder, the command intake and the run scorer.
add_library(bldc_drive_server
  drive_server.cpp
  fault_text.cpp
  command_intake.cpp
  run_scorer.cpp
  telemetry_encoder.cpp
  refiner_thread.cpp
  lcm_contract.cpp  # static_asserts only: the LCM constants against the C++ enums
)
add_library(bldc::drive_server ALIAS bldc_drive_server)
target_include_directories(bldc_drive_server PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(bldc_drive_server
  PUBLIC bldc::core bldc::config bldc::command_validation bldc::drivers bldc::rt bldc::report
         bldc::lcm_runtime
  PRIVATE fmt::fmt bldc_warnings)

add_executable(bldc-drive bldc_drive_main.cpp)
target_link_libraries(bldc-drive PRIVATE bldc::drive_server bldc::config CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json bldc_warnings)
