# bldc_add_test(NAME <name> SOURCES <files...> LIBS <targets...> LABELS <labels...> [SERIAL])
# One GoogleTest executable per unit; every test case is registered with ctest and labelled
# so that `ctest -L unit` (fast), `-L plant`, `-L sim` pick a set.
# BLDC_TEST_LABELS (the sanitizer presets: unit;integration, what scripts/sanitize runs): a test
# program with none of these labels is left out of the build (EXCLUDE_FROM_ALL, so it can still
# be built by name) and registers no tests. Empty (the default): every test program.
set(BLDC_TEST_LABELS "" CACHE STRING "Build only the GoogleTest programs with one of these labels (empty: all)")
function(bldc_add_test)
  cmake_parse_arguments(T "SERIAL" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  set(wanted TRUE)
  if(BLDC_TEST_LABELS)
    set(wanted FALSE)
    foreach(label IN LISTS T_LABELS)
      if(label IN_LIST BLDC_TEST_LABELS)
        set(wanted TRUE)
      endif()
    endforeach()
  endif()
  if(wanted)
    add_executable(${T_NAME} ${T_SOURCES})
  else()
    add_executable(${T_NAME} EXCLUDE_FROM_ALL ${T_SOURCES})
  endif()
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main bldc_warnings)
  if(wanted)
    # SERIAL: tests that start real-time processes on both CPUs must not share them.
    gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" RUN_SERIAL ${T_SERIAL}
                         DISCOVERY_TIMEOUT 30)
  endif()
endfunction()

add_subdirectory(support)  # test doubles shared by several suites
add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(plant)
add_subdirectory(sim)
add_subdirectory(lcm)
add_subdirectory(rt)
add_subdirectory(drivers)
add_subdirectory(plant_app)
add_subdirectory(firmware)  # the inverter firmware library, on the host (and qemu: mcu)
add_subdirectory(server)
add_subdirectory(can)
add_subdirectory(spy)
add_subdirectory(tools)
add_subdirectory(ctl)
add_subdirectory(install)
add_subdirectory(fuzz)
