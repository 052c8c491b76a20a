bldc_add_test(NAME sim_closed_loop_test SOURCES closed_loop_test.cpp LIBS bldc::sim LABELS sim)
bldc_add_test(NAME sim_identification_trial_test SOURCES identification_trial_test.cpp
              LIBS bldc::sim LABELS sim)
bldc_add_test(NAME sim_tracking_trial_test SOURCES tracking_trial_test.cpp LIBS bldc::sim
              LABELS sim)
