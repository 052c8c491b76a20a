# bldc-plant: its command line (unit, in-process) and the real process behind EmulatorDriver
# (integration: bit-identity with the in-process plant and RunScenario, watchdog, link loss,
# exit codes). The process tests start real-time plants on the CPUs: SERIAL.
bldc_add_test(NAME plant_app_options_test SOURCES plant_app_options_test.cpp
              LIBS bldc::plant_app LABELS unit)
bldc_add_test(NAME plant_app_process_test SOURCES plant_process_test.cpp
              LIBS bldc::drivers bldc::plant bldc::sim bldc::rt LABELS integration SERIAL)
target_compile_definitions(plant_app_process_test PRIVATE
  BLDC_PLANT_EXE="$<TARGET_FILE:bldc-plant>")
add_dependencies(plant_app_process_test bldc-plant)
# One executable for the in-process integration tests: each program costs a link (in CI, three).
bldc_add_test(NAME plant_app_integration_test
              SOURCES truth_publisher_test.cpp emulator_server_test.cpp
                      can_inverter_server_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::plant_app bldc::drivers bldc::sim bldc::report bldc::lcm_runtime
                   bldc::test_fake_can_bus
              LABELS integration)
