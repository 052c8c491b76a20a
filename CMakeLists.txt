cmake_minimum_required(VERSION 3.25)
project(bldc_drive VERSION 0.1.0 DESCRIPTION "BLDC hardware-in-the-loop drive server" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)  # CMAKE_INSTALL_BINDIR, ..._DATADIR, ...: used by packaging/
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(BLDC_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(BLDC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(BLDC_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(BLDC_FUZZ "Build the libFuzzer targets of test/fuzz (clang; the fuzz preset)" OFF)

# Warnings live on an interface target that every project target links PRIVATE, so
# they never leak to consumers and there is no global add_compile_options.
add_library(bldc_warnings INTERFACE)
target_compile_options(bldc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion
  $<$<BOOL:${BLDC_WERROR}>:-Werror>)
# The same for the C of firmware/ (C11).
add_library(bldc_c_warnings INTERFACE)
target_compile_options(bldc_c_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wdouble-promotion
  -Wstrict-prototypes -Wmissing-prototypes -Wcast-qual -Wnull-dereference
  $<$<BOOL:${BLDC_WERROR}>:-Werror>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED COMPONENTS cvode arkode nvecserial sunlinsoldense sunmatrixdense)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)  # bldc::config
find_package(lcm 1.5 REQUIRED)  # from the project's .venv (pip install lcm==1.5.3)

add_subdirectory(firmware/inverter)  # the inverter's half of the CAN protocol, portable C11
add_subdirectory(src/core)     # pure core: Eigen + std only
add_subdirectory(src/config)   # the bench configuration file (TOML), for bldc-drive and bldc-plant
add_subdirectory(plant)        # SUNDIALS plant, depends on core
add_subdirectory(src/report)   # run summaries (JSON, tables) shared by bldc-sim and bldc-drive
add_subdirectory(src/sim)      # in-process closed-loop scenario + the bldc-sim program
add_subdirectory(lcm_types)    # bldc_lcm message types
add_subdirectory(src/rt)       # real-time primitives: queues, mailbox, periodic timer, RT set-up
add_subdirectory(drivers)      # wire contracts, transports, the drive's links (emulator, CAN)
add_subdirectory(src/server)    # bldc-drive, the drive server
add_subdirectory(src/replay)   # bldc-replay: the identifiers over a recorded log
add_subdirectory(python)       # bldc-ctl and the bldc Python module (bldc.Drive)
add_subdirectory(packaging)    # cmake --install: programs, files, bldcConfig.cmake, systemd unit

if(BLDC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(test)
endif()
if(BLDC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(test/bench)
endif()
