# Cost of one MotorPlant::Step (one 100 µs period) with CVODE BDF against ARKODE ERK, on the
# paper's identification input and on the drive's closed-loop voltages (Google Benchmark; run
# by scripts/bench). include()d by the lead from test/bench/CMakeLists.txt (puts the program
# in build/test/bench/, where scripts/bench looks) or the root; paths are relative to this file.
add_executable(bench_plant_step ${CMAKE_CURRENT_LIST_DIR}/plant_step_bench.cpp)
target_link_libraries(bench_plant_step PRIVATE bldc::plant benchmark::benchmark bldc_warnings)
