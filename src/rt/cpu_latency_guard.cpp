#include "bldc/rt/cpu_latency_guard.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <system_error>

namespace bldc::rt {

CpuLatencyGuard::CpuLatencyGuard(int max_latency_us) {
  fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) {
    error_ = std::string("/dev/cpu_dma_latency: ") + std::generic_category().message(errno);
    return;
  }
  const std::int32_t value = max_latency_us;
  if (::write(fd_, &value, sizeof(value)) != static_cast<ssize_t>(sizeof(value))) {
    error_ = std::string("write /dev/cpu_dma_latency: ") + std::generic_category().message(errno);
    ::close(fd_);
    fd_ = -1;
  }
}

CpuLatencyGuard::~CpuLatencyGuard() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace bldc::rt
