#pragma once
/// Start-up of a real-time thread: SCHED_FIFO, CPU pinning, locked and prefaulted memory.
/// Start-up only: these calls may allocate and make slow system calls; never call them from
/// the loop itself.

#include <cstddef>
#include <string>

namespace bldc::rt {

/// What a thread asks for. The defaults ask for nothing except a prefaulted stack.
struct RealtimeRequest {
  int priority = 0;  ///< SCHED_FIFO priority 1..99; 0 = leave the scheduling policy alone
  int cpu = -1;      ///< pin this thread to this CPU (0 .. online CPUs − 1); -1 = no pinning
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE): process-wide
  std::size_t prefault_stack_bytes = 256 * 1024;  ///< stack touched now [bytes]; 0 = none
};

/// What was granted. Items not requested stay false.
struct RealtimeReport {
  bool fifo_granted = false;
  bool cpu_pinned = false;
  bool memory_locked = false;
  /// Stack prefaulted [bytes]: the request, capped at half this thread's stack and 8 MiB.
  std::size_t stack_prefaulted_bytes = 0;
  /// One line per invalid or refused item, naming the value and giving the strerror text;
  /// empty when everything requested was granted.
  std::string problems;

  /// True when every item req asks for was granted and nothing was refused.
  bool AllGranted(const RealtimeRequest& req) const noexcept;
};

/// Checks req without changing anything: priority 0 or in SCHED_FIFO's range (1..99), cpu -1 or
/// an online CPU. Returns one line per bad value (naming it), empty when req is valid.
std::string ValidateRealtimeRequest(const RealtimeRequest& req);

/// Applies req to the calling thread, in this order: pin to req.cpu, mlockall, prefault the
/// stack, SCHED_FIFO at req.priority. Invalid items (see ValidateRealtimeRequest) are skipped;
/// valid ones are still attempted. Never throws for a refusal (EPERM in a container, say):
/// each refusal becomes a line of problems, which the caller should print as a warning.
RealtimeReport ApplyRealtimeToThisThread(const RealtimeRequest& req);

}  // namespace bldc::rt

namespace bldc::rt {

/// Lets the calling thread run on every online CPU but `cpu` (start-up only): the drive's
/// non-real-time threads keep off the control thread's CPU. Empty on success, or why not
/// (including "only one CPU online").
std::string AvoidCpuForThisThread(int cpu);

}  // namespace bldc::rt
