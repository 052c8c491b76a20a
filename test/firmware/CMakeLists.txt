# The inverter firmware library (firmware/inverter): its own C tests on the host, and the
# drive's C++ codec against the library's codec (one protocol, two precisions).
add_test(NAME FirmwareInverterTestsOnHost COMMAND bldc_inv_test)
set_tests_properties(FirmwareInverterTestsOnHost PROPERTIES LABELS "unit;firmware"
                     PASS_REGULAR_EXPRESSION "[0-9]+ passed, 0 failed")
bldc_add_test(NAME firmware_codec_test SOURCES firmware_codec_test.cpp
              LIBS bldc::wire bldc::inv LABELS unit)
