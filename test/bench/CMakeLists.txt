# Google Benchmark programs (run by scripts/bench; not part of ctest: speed is measured, not tested).
add_executable(bench_drive_step drive_step_bench.cpp)
target_link_libraries(bench_drive_step PRIVATE bldc::core benchmark::benchmark bldc_warnings)
include(${CMAKE_CURRENT_SOURCE_DIR}/rt.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/plant.cmake)
