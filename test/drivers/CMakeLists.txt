# The emulator link: its wire format (bldc::wire, pure codec: unit), the SOCK_SEQPACKET
# transport (bldc::transport) and EmulatorDriver against a scripted fake emulator on a real
# socket (integration); the Driver seam's own parts (unit).
# One executable per label: each program costs a link (and, in CI, three).
bldc_add_test(NAME drivers_unit_test
              SOURCES emulator_protocol_test.cpp link_bookkeeping_test.cpp driver_test.cpp
                      ../support/alloc_counter.cpp
              LIBS bldc::drivers bldc::wire LABELS unit)
bldc_add_test(NAME drivers_integration_test
              SOURCES unix_seqpacket_test.cpp emulator_driver_test.cpp lockstep_ring_test.cpp
                      ../support/alloc_counter.cpp
              LIBS bldc::drivers bldc::transport bldc::rt LABELS integration)
