# The emulator link: its wire format (bldc::wire, pure codec: unit), the SOCK_SEQPACKET
# transport (bldc::transport) and EmulatorDriver against a scripted fake emulator on a real
# socket (integration); the Driver seam's own parts (unit).
bldc_add_test(NAME drivers_emulator_protocol_test SOURCES emulator_protocol_test.cpp
              LIBS bldc::wire LABELS unit)
bldc_add_test(NAME drivers_unix_seqpacket_test SOURCES unix_seqpacket_test.cpp
              LIBS bldc::transport bldc::rt LABELS integration)
bldc_add_test(NAME drivers_emulator_driver_test
              SOURCES emulator_driver_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::drivers bldc::rt LABELS integration)
bldc_add_test(NAME drivers_link_bookkeeping_test
              SOURCES link_bookkeeping_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::drivers LABELS unit)
bldc_add_test(NAME drivers_driver_test SOURCES driver_test.cpp LIBS bldc::drivers LABELS unit)
