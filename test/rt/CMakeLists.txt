# bldc::rt: single-threaded logic is `unit`; the threaded stress tests and the timing tests
# (which sleep on the real clock) are `integration`, and SERIAL: the stress tests want both
# CPUs and the timing tests want an idle one. Each takes well under 2 s alone, and the stress
# tests are meant to be run under ThreadSanitizer too (the tsan preset).
bldc_add_test(NAME rt_clock_test SOURCES clock_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_spsc_queue_test SOURCES spsc_queue_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_spsc_queue_stress_test SOURCES spsc_queue_stress_test.cpp
              LIBS bldc::rt LABELS integration SERIAL)
bldc_add_test(NAME rt_latest_value_test SOURCES latest_value_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_latest_value_stress_test SOURCES latest_value_stress_test.cpp
              LIBS bldc::rt LABELS integration SERIAL)
bldc_add_test(NAME rt_slot_plan_test SOURCES slot_plan_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_periodic_timer_test SOURCES periodic_timer_test.cpp
              LIBS bldc::rt LABELS integration SERIAL)
bldc_add_test(NAME rt_latency_histogram_test SOURCES latency_histogram_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_realtime_setup_test SOURCES realtime_setup_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_realtime_apply_test SOURCES realtime_apply_test.cpp
              LIBS bldc::rt LABELS integration)
bldc_add_test(NAME rt_stop_flag_test SOURCES stop_flag_test.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_no_allocation_test
              SOURCES no_allocation_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::rt LABELS unit)
