# bldc_lcm message types: the codec alone (unit, no LCM runtime) and a publish/subscribe round
# trip through an in-process memq:// LCM (integration, links bldc::lcm_runtime).
bldc_add_test(NAME lcm_types_test SOURCES lcm_types_test.cpp
  LIBS bldc::lcm_types LABELS unit)
bldc_add_test(NAME lcm_runtime_test SOURCES lcm_memq_test.cpp lcm_all_types_test.cpp
  LIBS bldc::lcm_runtime LABELS integration)
