#include "bldc/rt/realtime_setup.hpp"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <system_error>

namespace bldc::rt {
namespace {

constexpr std::size_t kPageBytes = 4096;
// Whatever the stack claims: the main thread reports its rlimit, which may be "unlimited".
constexpr std::size_t kMaxPrefaultBytes = 8 * 1024 * 1024;

std::string ErrorText(int error) { return std::system_category().message(error); }

int OnlineCpus() noexcept {
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  return online > 0 ? static_cast<int>(online) : 1;
}

/// Size of the calling thread's stack [bytes], 0 if unknown.
std::size_t ThisThreadStackBytes() noexcept {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  std::size_t bytes = 0;
  if (pthread_attr_getstacksize(&attr, &bytes) != 0) bytes = 0;
  pthread_attr_destroy(&attr);
  return bytes;
}

/// Touches bytes of stack below the caller's frame so that the pages are mapped (and, after
/// mlockall, locked) before the loop runs. noinline: the alloca is released on return.
[[gnu::noinline]] void PrefaultStack(std::size_t bytes) noexcept {
  auto* stack = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += kPageBytes) stack[i] = 0;
  stack[bytes - 1] = 0;
}

/// SCHED_FIFO priority 1..99 (0 means "leave the policy alone" and is not applied).
bool FifoPriorityValid(int priority) noexcept {
  return priority >= sched_get_priority_min(SCHED_FIFO) &&
         priority <= sched_get_priority_max(SCHED_FIFO);
}

bool CpuValid(int cpu) noexcept { return cpu >= 0 && cpu < OnlineCpus() && cpu < CPU_SETSIZE; }

void AddProblem(std::string& problems, const std::string& line) {
  problems += line;
  problems += '\n';
}

}  // namespace

bool RealtimeReport::AllGranted(const RealtimeRequest& req) const noexcept {
  return problems.empty() && (req.priority == 0 || fifo_granted) && (req.cpu < 0 || cpu_pinned) &&
         (!req.lock_memory || memory_locked);
}

std::string ValidateRealtimeRequest(const RealtimeRequest& req) {
  std::string problems;
  if (req.priority != 0 && !FifoPriorityValid(req.priority)) {
    AddProblem(problems, "SCHED_FIFO priority " + std::to_string(req.priority) + " is outside " +
                             std::to_string(sched_get_priority_min(SCHED_FIFO)) + ".." +
                             std::to_string(sched_get_priority_max(SCHED_FIFO)) +
                             " (0 leaves the policy alone)");
  }
  if (req.cpu != -1 && !CpuValid(req.cpu)) {
    const int cpus = OnlineCpus();
    AddProblem(problems, "cpu " + std::to_string(req.cpu) + " does not exist: this machine has " +
                             std::to_string(cpus) + " online CPU(s), 0.." +
                             std::to_string(cpus - 1) + " (-1 = no pinning)");
  }
  return problems;
}

RealtimeReport ApplyRealtimeToThisThread(const RealtimeRequest& req) {
  RealtimeReport report;
  report.problems = ValidateRealtimeRequest(req);

  if (CpuValid(req.cpu)) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(req.cpu), &set);
    const int error = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (error == 0) {
      report.cpu_pinned = true;
    } else {
      AddProblem(report.problems,
                 "pinning to cpu " + std::to_string(req.cpu) + " refused: " + ErrorText(error));
    }
  }

  if (req.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      report.memory_locked = true;
    } else {
      const int error = errno;
      AddProblem(report.problems,
                 "mlockall(MCL_CURRENT | MCL_FUTURE) refused: " + ErrorText(error) +
                     " (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)");
    }
  }

  if (req.prefault_stack_bytes > 0) {
    const std::size_t stack_bytes = ThisThreadStackBytes();
    const std::size_t limit_bytes =
        stack_bytes > 0 ? std::min(stack_bytes / 2, kMaxPrefaultBytes) : kMaxPrefaultBytes;
    std::size_t bytes = req.prefault_stack_bytes;
    if (bytes > limit_bytes) {
      bytes = limit_bytes;
      AddProblem(report.problems,
                 "prefault_stack_bytes " + std::to_string(req.prefault_stack_bytes) +
                     " exceeds the limit (half of this thread's " + std::to_string(stack_bytes) +
                     "-byte stack, at most " + std::to_string(kMaxPrefaultBytes) +
                     "); prefaulted " + std::to_string(bytes));
    }
    PrefaultStack(bytes);
    report.stack_prefaulted_bytes = bytes;
  }

  if (req.priority != 0 && FifoPriorityValid(req.priority)) {
    sched_param param{};
    param.sched_priority = req.priority;
    const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (error == 0) {
      report.fifo_granted = true;
    } else {
      AddProblem(report.problems, "SCHED_FIFO priority " + std::to_string(req.priority) +
                                      " refused: " + ErrorText(error) +
                                      " (needs CAP_SYS_NICE or an rtprio limit)");
    }
  }
  return report;
}

}  // namespace bldc::rt

namespace bldc::rt {

std::string AvoidCpuForThisThread(int cpu) {
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  if (online < 2) return "only one CPU online";
  if (cpu < 0 || cpu >= online) return "cpu " + std::to_string(cpu) + " is not an online CPU";
  cpu_set_t set;
  CPU_ZERO(&set);
  for (long c = 0; c < online; ++c) {
    if (c != cpu) CPU_SET(static_cast<std::size_t>(c), &set);
  }
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  return rc == 0 ? std::string()
                 : std::string("pthread_setaffinity_np: ") + std::generic_category().message(rc);
}

}  // namespace bldc::rt
