#include "bldc/rt/stop_flag.hpp"

#include <atomic>
#include <csignal>

namespace bldc::rt {
namespace {

// Reached from a signal handler, so it must be lock-free (async-signal-safe).
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void OnStopSignal(int /*signal*/) { g_stop_requested.store(true); }

}  // namespace

bool InstallStopSignalHandlers() noexcept {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = static_cast<int>(SA_RESTART | SA_RESETHAND);  // glibc spells them unsigned
  return sigaction(SIGINT, &action, nullptr) == 0 && sigaction(SIGTERM, &action, nullptr) == 0;
}

bool StopRequested() noexcept { return g_stop_requested.load(); }

void RequestStop() noexcept { g_stop_requested.store(true); }

void ClearStopRequest() noexcept { g_stop_requested.store(false); }

}  // namespace bldc::rt
