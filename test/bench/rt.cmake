# Wake-up latency benchmark of bldc::rt::PeriodicTimer (plain main, prints JSON; compare with
# scripts/lib/cyclictest_percentiles.py). include()d by the lead from test/bench/CMakeLists.txt
# or the root; paths are relative to this file, so either works.
add_executable(bench_periodic_timer ${CMAKE_CURRENT_LIST_DIR}/periodic_timer_bench.cpp)
target_link_libraries(bench_periodic_timer PRIVATE bldc::rt bldc_warnings)
