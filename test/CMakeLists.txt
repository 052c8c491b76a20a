# bldc_add_test(NAME <name> SOURCES <files...> LIBS <targets...> LABELS <labels...> [SERIAL])
# One GoogleTest executable per unit; every test case is registered with ctest and labelled
# so that `ctest -L unit` (fast), `-L plant`, `-L sim` pick a set.
function(bldc_add_test)
  cmake_parse_arguments(T "SERIAL" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main bldc_warnings)
  # SERIAL: tests that start real-time processes on both CPUs must not share them.
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" RUN_SERIAL ${T_SERIAL}
                       DISCOVERY_TIMEOUT 30)
endfunction()

add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(plant)
add_subdirectory(sim)
add_subdirectory(lcm)
add_subdirectory(rt)
add_subdirectory(drivers)
add_subdirectory(plant_app)
add_subdirectory(drive)
add_subdirectory(can)
add_subdirectory(spy)
add_subdirectory(tools)
add_subdirectory(install)
add_subdirectory(fuzz)
