bldc_add_test(NAME sim_closed_loop_test SOURCES closed_loop_test.cpp LIBS bldc::sim LABELS sim)
