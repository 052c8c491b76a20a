# Run summaries shared by bldc-sim and bldc-drive (tracking windows, peaks, JSON, table).
add_library(bldc_report run_summary.cpp)
add_library(bldc::report ALIAS bldc_report)
target_include_directories(bldc_report PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_report PUBLIC bldc::core nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt bldc_warnings)
