# One executable: each program costs a link (and, in CI, three).
bldc_add_test(NAME core_unit_test
              SOURCES phase_profiles_test.cpp identifier_test.cpp gpi_test.cpp
                      control_core_test.cpp drive_state_machine_test.cpp
                      output_error_fit_test.cpp check_test.cpp speed_pll_test.cpp
                      actuation_predictor_test.cpp parameter_schedule_test.cpp
                      winding_temperature_test.cpp online_estimator_test.cpp
                      ../support/alloc_counter.cpp
              LIBS bldc::core LABELS unit)
