# CAN: the bus seam (FakeCanBus, SocketCanBus start-up errors) and the inverter protocol codec
# with its E2E checks (unit); the DBC consistency check decodes codec output with cantools.
# One executable for the unit tests: each program costs a link (and, in CI, three).
bldc_add_test(NAME can_unit_test
              SOURCES can_bus_test.cpp can_inverter_protocol_test.cpp can_driver_test.cpp
                      ../support/alloc_counter.cpp
              LIBS bldc::drivers bldc::transport bldc::wire bldc::rt bldc::test_fake_can_bus
              LABELS unit)

# Test-only program: prints encoded frames (candump -L) and their values (JSON).
add_executable(can_codec_dump can_codec_dump.cpp)
target_link_libraries(can_codec_dump PRIVATE bldc::wire bldc_warnings)
set(BLDC_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
add_test(NAME CanDbcMatchesCodec
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/dbc_check.py
                 --dump $<TARGET_FILE:can_codec_dump>
                 --dbc ${PROJECT_SOURCE_DIR}/drivers/can/bldc_inverter.dbc
                 --workdir ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(CanDbcMatchesCodec PROPERTIES LABELS unit)
# CanDriver over FakeCanLink (test/support) with a fake inverter on the other endpoint (unit).
# SocketCanBus and CanDriver on vcan0 (label socketcan): skips where the kernel has no AF_CAN.
bldc_add_test(NAME can_socketcan_vcan_test SOURCES socketcan_vcan_test.cpp
              LIBS bldc::drivers LABELS socketcan)
# The same tests inside a qemu VM whose kernel has SocketCAN (scripts/vmrun): they must run
# there, not skip (BLDC_REQUIRE_AF_CAN=1). 77 = qemu or the kernel package is unavailable.
# The VM tests (label vm) hold the lock qemu_vm: one VM at a time, beside the tests that may
# share the CPUs (never beside a RUN_SERIAL one, which starts real-time processes).
add_test(NAME SocketCanInVm
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/vmrun --rw ${PROJECT_BINARY_DIR} --
                 env BLDC_REQUIRE_AF_CAN=1 $<TARGET_FILE:can_socketcan_vcan_test>)
set_tests_properties(SocketCanInVm PROPERTIES LABELS "integration;vm" RESOURCE_LOCK qemu_vm
                     SKIP_RETURN_CODE 77 TIMEOUT 300)
# The paper's scenario through SocketCAN in the VM: bldc-drive --driver can against bldc-plant
# --can-if vcan0 (a virtual inverter), compared with the emulator link's summary; candump of the
# runs decoded with the DBC; the inverter and the drive killed mid-run; start-up errors.
add_test(NAME PaperOverVcanInVm
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/vmrun --rw ${PROJECT_BINARY_DIR} --
                 ${CMAKE_CURRENT_SOURCE_DIR}/paper_over_vcan.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/paper_over_vcan ${BLDC_VENV_PYTHON})
set_tests_properties(PaperOverVcanInVm PROPERTIES LABELS "integration;vm" RESOURCE_LOCK qemu_vm
                     SKIP_RETURN_CODE 77 TIMEOUT 600
                     ENVIRONMENT BLDC_VM_TIMEOUT=540)
