# bldc_inv: the inverter's half of the CAN protocol as a portable C11 library (no heap, no OS,
# no libm). Built here for the host (the virtual inverter in bldc-plant runs it, the drive's
# C++ codec takes its protocol constants); firmware/inverter/mcu builds it for a Cortex-M4F.
add_library(bldc_inv STATIC
  src/protocol.c
  src/e2e.c
  src/guard.c
  src/inverter.c
)
add_library(bldc::inv ALIAS bldc_inv)
target_include_directories(bldc_inv PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(bldc_inv PUBLIC c_std_11)
set_target_properties(bldc_inv PROPERTIES C_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
# Floats rounded as written (no fused multiply-add): the host and the MCU encode alike.
target_compile_options(bldc_inv PRIVATE -ffp-contract=off)
target_link_libraries(bldc_inv PRIVATE bldc_c_warnings)

if(BLDC_BUILD_TESTS)
  add_executable(bldc_inv_test
    test/inverter_test.c test/guard_test.c test/frame_vectors.c test/fake_port.c test/check.c test/host_main.c)
  target_compile_options(bldc_inv_test PRIVATE -ffp-contract=off)
  target_link_libraries(bldc_inv_test PRIVATE bldc::inv bldc_c_warnings)
  set_target_properties(bldc_inv_test PROPERTIES C_EXTENSIONS OFF)
endif()
