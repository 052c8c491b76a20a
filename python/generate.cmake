# cmake -DHEADER=lcm_channels.hpp -DDRIVE=bldc-drive -DOUT_DIR=dir -P generate.cmake
# Writes OUT_DIR/_channels.py (the constants of lcm_channels.hpp) and OUT_DIR/drive_defaults.toml
# (bldc-drive --print-config). Fails when the header no longer has the lines it reads.
file(STRINGS ${HEADER} _lines REGEX "inline constexpr std::(string_view|size_t) k[A-Za-z]+ = ")
set(_py "\"\"\"Generated from include/bldc/server/lcm_channels.hpp by python/generate.cmake: do not edit.\"\"\"\n\n")
string(APPEND _py "SUFFIXES = {\n")
set(_default "")
set(_count 0)
foreach(_line IN LISTS _lines)
  if(_line MATCHES "kSuffix([A-Za-z]+) = \"([A-Z_]+)\"")
    string(APPEND _py "    \"${CMAKE_MATCH_1}\": \"${CMAKE_MATCH_2}\",\n")
    math(EXPR _count "${_count} + 1")
  elseif(_line MATCHES "kDefaultDriveName = \"([A-Za-z0-9_]+)\"")
    set(_default "${CMAKE_MATCH_1}")
  endif()
endforeach()
string(APPEND _py "}\n")
if(_count LESS 8 OR _default STREQUAL "")
  message(FATAL_ERROR "${HEADER}: found ${_count} kSuffix... constants and default name "
                      "'${_default}'; python/generate.cmake no longer understands the header")
endif()
string(APPEND _py "DEFAULT_NAME = \"${_default}\"\n")
file(WRITE ${OUT_DIR}/_channels.py "${_py}")

execute_process(COMMAND ${DRIVE} --print-config OUTPUT_FILE ${OUT_DIR}/drive_defaults.toml
                RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "${DRIVE} --print-config failed (${_rc}): ${_err}")
endif()
