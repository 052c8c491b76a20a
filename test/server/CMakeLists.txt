# The drive server: command validation, run scoring, fault text and the refiner thread (unit), the two programs as processes
# (integration).
# One executable for the server's unit tests: each program costs a link and, in CI, three.
bldc_add_test(NAME drive_server_unit_test
              SOURCES command_validation_test.cpp run_scorer_test.cpp fault_text_test.cpp
                      refiner_thread_test.cpp
              LIBS bldc::drive_server bldc::config LABELS unit)
bldc_add_test(NAME drive_processes_test SOURCES processes_test.cpp ../support/child_process.cpp
              LIBS bldc::sim bldc::report nlohmann_json::nlohmann_json LABELS integration SERIAL)
target_compile_definitions(drive_processes_test PRIVATE
  BLDC_PLANT_BIN="$<TARGET_FILE:bldc-plant>" BLDC_DRIVE_BIN="$<TARGET_FILE:bldc-drive>"
  BLDC_SIM_BIN="$<TARGET_FILE:bldc-sim>")
add_dependencies(drive_processes_test bldc-plant bldc-drive bldc-sim)
bldc_add_test(NAME drive_lcm_commands_test SOURCES lcm_commands_test.cpp ../support/child_process.cpp
              LIBS bldc::lcm_runtime nlohmann_json::nlohmann_json LABELS integration SERIAL)
target_compile_definitions(drive_lcm_commands_test PRIVATE
  BLDC_PLANT_BIN="$<TARGET_FILE:bldc-plant>" BLDC_DRIVE_BIN="$<TARGET_FILE:bldc-drive>")
add_dependencies(drive_lcm_commands_test bldc-plant bldc-drive)
# The drive server over CAN in one process (CanDriver on FakeCanLink against the virtual
# inverter): the paper's run with the CAN counters on LCM, and each CAN fault's safe state.
bldc_add_test(NAME drive_can_server_test SOURCES can_drive_server_test.cpp
              LIBS bldc::drive_server bldc::plant_app bldc::lcm_runtime bldc::test_fake_can_bus
              LABELS integration SERIAL)
# docs/faults.md is bldc-drive --fault-table's output: the documented table cannot drift from
# the code's (regenerate: build/src/server/bldc-drive --fault-table > docs/faults.md).
add_test(NAME FaultTableDocIsCurrent
         COMMAND sh -c "\"$1\" --fault-table | diff -u \"$2\" -" sh $<TARGET_FILE:bldc-drive>
                 ${PROJECT_SOURCE_DIR}/docs/faults.md)
set_tests_properties(FaultTableDocIsCurrent PROPERTIES LABELS unit)
# ... and it is the table of the configuration it is given, not of the defaults.
add_test(NAME FaultTableFollowsTheConfiguration
         COMMAND sh -c "\"$1\" --fault-table --over-current-trip-A 12 | grep -qF '`limits.over_current_trip_A` (12 A)'"
                 sh $<TARGET_FILE:bldc-drive>)
set_tests_properties(FaultTableFollowsTheConfiguration PROPERTIES LABELS unit)
# Fault injection through the processes (bldc-plant --inject): each fault's safe state, reason
# and bound; the log of a faulted run (lcm-logger from .venv) holds every sample up to it.
file(GLOB _bldc_lcm_logger "${PROJECT_SOURCE_DIR}/.venv/lib/python3*/site-packages/bin/lcm-logger")
bldc_add_test(NAME drive_fault_injection_test SOURCES fault_injection_test.cpp
              ../support/child_process.cpp
              LIBS bldc::lcm_runtime nlohmann_json::nlohmann_json LABELS integration SERIAL)
target_compile_definitions(drive_fault_injection_test PRIVATE
  BLDC_PLANT_BIN="$<TARGET_FILE:bldc-plant>" BLDC_DRIVE_BIN="$<TARGET_FILE:bldc-drive>"
  BLDC_LCM_LOGGER="${_bldc_lcm_logger}")
add_dependencies(drive_fault_injection_test bldc-plant bldc-drive)
