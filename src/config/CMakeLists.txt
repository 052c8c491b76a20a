# bldc::config: the bench configuration (one TOML file per motor / bench) read by bldc-drive and
# bldc-plant: schema, reader, writer, the key-naming checks and the command-line overrides.
# Above the core (its validators); below both programs. No SUNDIALS, LCM or sockets.
add_library(bldc_config
  bench_config.cpp
  cli_overrides.cpp
  command_line.cpp
  config_file.cpp
  schema_checks.cpp
)
add_library(bldc::config ALIAS bldc_config)
target_include_directories(bldc_config PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(bldc_config
  PUBLIC bldc::core CLI11::CLI11
  PRIVATE tomlplusplus::tomlplusplus fmt::fmt bldc_warnings)
