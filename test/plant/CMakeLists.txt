# Plant tests: the CVODE and ARKODE owners, the motor plant against closed-form and
# conservation results and (with ARKODE ERK) against the tight CVODE plant, the load profile and
# the noise model (label "plant"); the Jacobian and ERK-owner checks are fast "unit" tests.
# One executable per label: each program costs a link (and, in CI, three).
bldc_add_test(NAME plant_test
              SOURCES cvode_integrator_test.cpp motor_plant_test.cpp load_profile_test.cpp
                      noise_model_test.cpp no_allocation_test.cpp motor_plant_erk_test.cpp
                      scheduled_plant_test.cpp
              LIBS bldc::plant LABELS plant)
bldc_add_test(NAME plant_unit_test SOURCES motor_jacobian_test.cpp arkode_integrator_test.cpp
              LIBS bldc::plant LABELS unit)
