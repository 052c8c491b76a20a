bldc_add_test(NAME core_phase_profiles_test SOURCES phase_profiles_test.cpp
              LIBS bldc::core LABELS unit)
bldc_add_test(NAME core_identifier_test SOURCES identifier_test.cpp
              LIBS bldc::core LABELS unit)
bldc_add_test(NAME core_gpi_test SOURCES gpi_test.cpp
              LIBS bldc::core LABELS unit)
bldc_add_test(NAME core_control_core_test SOURCES control_core_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::core LABELS unit)
bldc_add_test(NAME core_drive_state_machine_test SOURCES drive_state_machine_test.cpp ../support/alloc_counter.cpp
              LIBS bldc::core LABELS unit)
bldc_add_test(NAME core_output_error_fit_test SOURCES output_error_fit_test.cpp
              LIBS bldc::core LABELS unit)
bldc_add_test(NAME core_check_test SOURCES check_test.cpp
              LIBS bldc::core LABELS unit)
