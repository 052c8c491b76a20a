# Fuzz targets (libFuzzer's LLVMFuzzerTestOneInput, one file each) and their corpora in
# corpus/<target>/ (seeds and every crash found, kept as a regression input).
#   * Always (any compiler): <target>_replay, the target with corpus_main.cpp instead of
#     libFuzzer, and a unit test that runs it over the whole corpus.
#   * BLDC_FUZZ=ON (clang only; the fuzz preset, scripts/fuzz): <target>, linked with libFuzzer.
# A new target: add its file and its corpus folder to the list below (name, source, libraries);
# scripts/fuzz picks it up from bldc_fuzz_targets.txt.
set(_fuzz_targets
  "can_codec_fuzz|can_codec_fuzz.cpp|bldc::wire"
  "emulator_protocol_fuzz|emulator_protocol_fuzz.cpp|bldc::wire"
  "drive_command_fuzz|drive_command_fuzz.cpp|bldc::command_validation"
  "config_parser_fuzz|config_parser_fuzz.cpp|bldc::config"
  "inverter_firmware_fuzz|inverter_firmware_fuzz.cpp|bldc::inv"
)

if(BLDC_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BLDC_FUZZ=ON needs clang (libFuzzer); this is ${CMAKE_CXX_COMPILER_ID}: "
                      "use the fuzz preset or scripts/fuzz")
endif()

set(_names "")
foreach(_entry IN LISTS _fuzz_targets)
  string(REPLACE "|" ";" _parts "${_entry}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _src)
  list(GET _parts 2 _libs)
  list(APPEND _names ${_name})
  add_executable(${_name}_replay ${_src} corpus_main.cpp)
  target_link_libraries(${_name}_replay PRIVATE ${_libs} bldc_warnings)
  add_test(NAME FuzzCorpusReplaysClean.${_name}
           COMMAND ${_name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_name})
  set_tests_properties(FuzzCorpusReplaysClean.${_name} PROPERTIES LABELS unit TIMEOUT 60)
  if(BLDC_FUZZ)
    add_executable(${_name} ${_src})
    target_link_libraries(${_name} PRIVATE ${_libs} bldc_warnings)
    target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
# For scripts/fuzz: the targets to build and run, one per line.
string(REPLACE ";" "\n" _names_lines "${_names}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bldc_fuzz_targets.txt "${_names_lines}\n")
