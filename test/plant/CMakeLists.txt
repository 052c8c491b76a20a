# Plant tests: the CVODE and ARKODE owners, the motor plant against closed-form and
# conservation results and (with ARKODE ERK) against the tight CVODE plant, the load profile and
# the noise model (label "plant"); the Jacobian and ERK-owner checks are fast "unit" tests.
bldc_add_test(NAME plant_cvode_integrator_test SOURCES cvode_integrator_test.cpp
              LIBS bldc::plant LABELS plant)
bldc_add_test(NAME plant_motor_plant_test SOURCES motor_plant_test.cpp
              LIBS bldc::plant LABELS plant)
bldc_add_test(NAME plant_load_profile_test SOURCES load_profile_test.cpp
              LIBS bldc::plant LABELS plant)
bldc_add_test(NAME plant_noise_model_test SOURCES noise_model_test.cpp
              LIBS bldc::plant LABELS plant)
bldc_add_test(NAME plant_motor_jacobian_test SOURCES motor_jacobian_test.cpp
              LIBS bldc::plant LABELS unit)
bldc_add_test(NAME plant_no_allocation_test SOURCES no_allocation_test.cpp
              LIBS bldc::plant LABELS plant)
bldc_add_test(NAME plant_arkode_integrator_test SOURCES arkode_integrator_test.cpp
              LIBS bldc::plant LABELS unit)
bldc_add_test(NAME plant_motor_plant_erk_test SOURCES motor_plant_erk_test.cpp
              LIBS bldc::plant LABELS plant)
