# The bench configuration: the shipped files, every error class, round trip and precedence
# (unit, in-process), and the same through the real bldc-drive and bldc-plant (integration).
bldc_add_test(NAME config_test SOURCES config_test.cpp
              LIBS bldc::config bldc::plant_app LABELS unit)
target_compile_definitions(config_test PRIVATE BLDC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_test(NAME ConfigThroughTheRealPrograms
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/config_cli_test.sh $<TARGET_FILE:bldc-drive>
                 $<TARGET_FILE:bldc-plant> ${PROJECT_SOURCE_DIR}/config ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(ConfigThroughTheRealPrograms PROPERTIES LABELS integration TIMEOUT 60)
