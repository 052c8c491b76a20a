# The inverter library for a Cortex-M4F (configure with cmake/arm-none-eabi-cortex-m4f.cmake;
# scripts/firmware does): the library as a firmware would link it, with its size and stack
# reports, and the test image for qemu -M mps2-an386 (semihosting).
cmake_minimum_required(VERSION 3.25)
project(bldc_inv_mcu LANGUAGES C)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type" FORCE)
endif()
set(INV ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wdouble-promotion
             -Wstrict-prototypes -Wmissing-prototypes -Wcast-qual -Werror)

add_library(bldc_inv STATIC ${INV}/src/protocol.c ${INV}/src/e2e.c ${INV}/src/guard.c
            ${INV}/src/inverter.c)
target_include_directories(bldc_inv PUBLIC ${INV}/include)
set_target_properties(bldc_inv PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
# -fcallgraph-info=su: per translation unit, the call graph with each function's frame, for
# the worst-case stack of the two calls (stack_report.py).
target_compile_options(bldc_inv PRIVATE ${WARNINGS} -ffp-contract=off -fstack-usage
                       -fcallgraph-info=su)

add_executable(bldc_inv_mcu_test.elf
  mcu_main.c startup.c
  ${INV}/test/inverter_test.c ${INV}/test/guard_test.c ${INV}/test/frame_vectors.c ${INV}/test/fake_port.c
  ${INV}/test/check.c)
target_include_directories(bldc_inv_mcu_test.elf PRIVATE ${INV}/test ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(bldc_inv_mcu_test.elf PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
target_compile_options(bldc_inv_mcu_test.elf PRIVATE ${WARNINGS} -ffp-contract=off)
target_link_libraries(bldc_inv_mcu_test.elf PRIVATE bldc_inv)
target_link_options(bldc_inv_mcu_test.elf PRIVATE
  -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld -Wl,-Map=bldc_inv_mcu_test.map)

# The STM32G4 port skeleton of docs/inverter_firmware.md, compiled against its stub headers
# (no vendor code): it must build with the library as a firmware would.
add_library(stm32g4_port_example STATIC ${INV}/port/stm32g4_example/inverter_port.c)
target_include_directories(stm32g4_port_example PRIVATE ${INV}/port/stm32g4_example/stub)
set_target_properties(stm32g4_port_example PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
target_compile_options(stm32g4_port_example PRIVATE ${WARNINGS})
target_link_libraries(stm32g4_port_example PRIVATE bldc_inv)
