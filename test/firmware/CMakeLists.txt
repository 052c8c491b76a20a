# The inverter firmware library (firmware/inverter): its own C tests on the host, and the
# drive's C++ codec against the library's codec (one protocol, two precisions).
add_test(NAME FirmwareInverterTestsOnHost COMMAND bldc_inv_test)
set_tests_properties(FirmwareInverterTestsOnHost PROPERTIES LABELS "unit;firmware"
                     PASS_REGULAR_EXPRESSION "[0-9]+ passed, 0 failed")
bldc_add_test(NAME firmware_codec_test SOURCES firmware_codec_test.cpp
              LIBS bldc::wire bldc::inv LABELS unit)
# The library cross-built for a Cortex-M4F and its tests on qemu -M mps2-an386, with the size
# report and the host/MCU frame identity (scripts/firmware; 77: the tools are missing).
add_test(NAME FirmwareOnCortexM4fInQemu
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/firmware --host-test $<TARGET_FILE:bldc_inv_test>)
set_tests_properties(FirmwareOnCortexM4fInQemu PROPERTIES LABELS "mcu;firmware"
                     SKIP_RETURN_CODE 77 TIMEOUT 300)
