#pragma once
/// Keeps the CPUs out of deep idle states while it lives, through the kernel's PM QoS interface
/// (/dev/cpu_dma_latency), as cyclictest does by default: the exit latency of a deep C-state
/// adds straight to every wake-up of a periodic loop. Start-up only; RAII (the request holds
/// while the file stays open).

#include <string>

namespace bldc::rt {

class CpuLatencyGuard {
 public:
  /// Requests a maximum wake-up latency of max_latency_us (0: stay in C0). On failure the
  /// guard is inactive and error() says why; nothing throws.
  explicit CpuLatencyGuard(int max_latency_us = 0);
  ~CpuLatencyGuard();
  CpuLatencyGuard(const CpuLatencyGuard&) = delete;
  CpuLatencyGuard& operator=(const CpuLatencyGuard&) = delete;

  bool active() const noexcept { return fd_ >= 0; }
  const std::string& error() const noexcept { return error_; }

 private:
  int fd_ = -1;
  std::string error_;
};

}  // namespace bldc::rt
