# bldc::rt: single-threaded logic is `unit`; the threaded stress tests and the timing tests
# (which sleep on the real clock) are `integration`, and SERIAL: the stress tests want both
# CPUs and the timing tests want an idle one. Each takes well under 2 s alone, and the stress
# tests are meant to be run under ThreadSanitizer too (the tsan preset).
# One executable per label and schedule: each program costs a link (and, in CI, three).
bldc_add_test(NAME rt_unit_test
              SOURCES clock_test.cpp spsc_queue_test.cpp latest_value_test.cpp slot_plan_test.cpp
                      sample_clock_test.cpp
                      latency_histogram_test.cpp realtime_setup_test.cpp stop_flag_test.cpp
                      no_allocation_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::rt LABELS unit)
bldc_add_test(NAME rt_stress_and_timing_test
              SOURCES spsc_queue_stress_test.cpp latest_value_stress_test.cpp
                      periodic_timer_test.cpp
              LIBS bldc::rt LABELS integration SERIAL)
bldc_add_test(NAME rt_realtime_apply_test SOURCES realtime_apply_test.cpp
              LIBS bldc::rt LABELS integration)
