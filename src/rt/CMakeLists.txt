# Real-time primitives: clock reads, the SPSC telemetry queue, the latest-value command mailbox,
# the absolute-deadline periodic timer, the sample clock's phase, RT thread set-up, the latency histogram, the stop flag.
# Standard library and POSIX only; nothing here links the core, the plant or LCM (the header-only
# defect check bldc/core/check.hpp is the one core header used).
find_package(Threads REQUIRED)

add_library(bldc_rt
  clock.cpp
  periodic_timer.cpp
  realtime_setup.cpp
  cpu_latency_guard.cpp
  latency_histogram.cpp
  sample_clock.cpp
  stop_flag.cpp
)
add_library(bldc::rt ALIAS bldc_rt)
target_include_directories(bldc_rt PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_rt PUBLIC Threads::Threads PRIVATE bldc_warnings)
target_compile_features(bldc_rt PUBLIC cxx_std_20)
