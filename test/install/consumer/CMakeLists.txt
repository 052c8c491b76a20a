# A project outside this one that uses the installed package: find_package(bldc), bldc::core and
# bldc::lcm_types. Configured against an install prefix by test/install (never the build tree).
cmake_minimum_required(VERSION 3.25)
project(bldc_consumer LANGUAGES CXX)

find_package(bldc 0.1 REQUIRED)
message(STATUS "bldc ${bldc_VERSION} from ${bldc_DIR}")

add_executable(bldc_consumer main.cpp)
# -Werror on the consumer's own code: the installed headers must compile cleanly in it.
target_compile_options(bldc_consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(bldc_consumer PRIVATE bldc::core bldc::lcm_types)
