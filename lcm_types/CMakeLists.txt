# bldc_lcm message types. lcm-gen (from the LCM 1.5.3 wheel in .venv, found by the top-level
# find_package(lcm)) turns each *.lcm file into a header-only C++ class under
# <build>/lcm_types/include/bldc_lcm/<type>.hpp, included as "bldc_lcm/<type>.hpp".
#
# Targets (both INTERFACE):
#   bldc::lcm_types    (alias of bldc_lcm): the generated headers and LCM's core types, enough to
#                      encode()/decode(); no library to link, no LCM runtime.
#   bldc::lcm_runtime  (alias of bldc_lcm_runtime): the above plus LCM's runtime, the imported
#                      target `lcm` (liblcm.so and lcm/lcm-cpp.hpp from .venv), to publish and
#                      subscribe. Prefer it to a bare `lcm`, which CMake would silently turn into
#                      -llcm (possibly Debian's old liblcm) if find_package(lcm) had not run.
#   bldc_lcm_python    (ALL): the Python classes, package bldc_lcm under
#                      <build>/lcm_types/python, for scripts/plot (put that folder on sys.path).
#
# In the .lcm files each field's comment sits on the line(s) above it: lcm-gen copies a comment
# into the generated header as the doc of the field that follows it.

include(${LCM_USE_FILE})  # lcm_wrap_types(), lcm_add_library()

set(BLDC_LCM_TYPES
  command_reply_t.lcm
  drive_command_t.lcm
  drive_samples_t.lcm
  drive_state_t.lcm
  drive_status_t.lcm
  link_stats_t.lcm
  loop_stats_t.lcm
  plant_params_t.lcm
  plant_samples_t.lcm
  identified_params_t.lcm
  motor_true_state_t.lcm
  winding_temperature_t.lcm
)

set(_bldc_lcm_include_dir ${CMAKE_CURRENT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${_bldc_lcm_include_dir})

lcm_wrap_types(
  CPP_HEADERS bldc_lcm_cpp_headers
  DESTINATION ${_bldc_lcm_include_dir}
  ${BLDC_LCM_TYPES}
)

lcm_add_library(bldc_lcm CPP ${bldc_lcm_cpp_headers})
# SYSTEM: generated code is not ours to fix, so it must not trip -Werror in the consumers.
target_include_directories(bldc_lcm SYSTEM INTERFACE
  $<BUILD_INTERFACE:${_bldc_lcm_include_dir}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)  # packaging/ installs the headers there
# LCM's lcm_coretypes.h encodes and decodes doubles through an int64_t* cast of the double*:
# with strict aliasing (-O2) GCC may then read a decoded field as the value it held before
# decode() (test/install/consumer saw zeros). Every user of the types gets the flag.
target_compile_options(bldc_lcm INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-strict-aliasing>)
add_library(bldc::lcm_types ALIAS bldc_lcm)

add_library(bldc_lcm_runtime INTERFACE)
target_link_libraries(bldc_lcm_runtime INTERFACE bldc_lcm lcm)
add_library(bldc::lcm_runtime ALIAS bldc_lcm_runtime)

# Java classes of the same types, packed as <build>/lcm_types/bldc_lcm_types.jar for lcm-spy
# (scripts/spy puts it on lcm-spy's class path, which then decodes every channel) and for Java
# tools. Compiled against the wheel's lcm.jar (the imported target lcm-java of lcmConfig.cmake).
# Part of the default build: a types jar that only builds on request would go stale unnoticed.
find_package(Java 11 REQUIRED COMPONENTS Development)  # javac + jar (default-jdk-headless)
include(UseJava)

set(_bldc_lcm_java_dir ${CMAKE_CURRENT_BINARY_DIR}/java)
file(MAKE_DIRECTORY ${_bldc_lcm_java_dir})
lcm_wrap_types(
  JAVA_SOURCES bldc_lcm_java_sources
  DESTINATION ${_bldc_lcm_java_dir}
  ${BLDC_LCM_TYPES}
)
add_jar(bldc_lcm_types_jar
  SOURCES ${bldc_lcm_java_sources}
  INCLUDE_JARS lcm-java
  OUTPUT_NAME bldc_lcm_types)
set(_bldc_lcm_python_dir ${CMAKE_CURRENT_BINARY_DIR}/python)
file(MAKE_DIRECTORY ${_bldc_lcm_python_dir})
lcm_wrap_types(
  PYTHON_SOURCES bldc_lcm_python_sources
  DESTINATION ${_bldc_lcm_python_dir}
  ${BLDC_LCM_TYPES}
)
add_custom_target(bldc_lcm_python ALL DEPENDS ${bldc_lcm_python_sources})
