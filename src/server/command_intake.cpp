#include "bldc/server/command_intake.hpp"

#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <thread>

#include "bldc/rt/clock.hpp"
#include "bldc/server/lcm_channels.hpp"
#include "bldc_lcm/command_reply_t.hpp"

namespace bldc::server {
namespace {
/// Commands LCM may queue for the publisher thread before it handles them (LCM's default is 30).
constexpr int kCommandQueueCapacity = 1000;
/// Lines of one kind logged per second at most; the rest are counted in one line.
constexpr int kLogLinesPerSecond = 5;

/// A flood of bad messages must not become a flood on stderr: Admit says whether this one may
/// print a line; at the start of each second the ones suppressed in the last are summed up.
class RateLimitedLog {
 public:
  explicit RateLimitedLog(const char* what) : what_(what) {}
  bool Admit(std::int64_t now_us) {
    if (now_us - window_start_us_ >= 1'000'000) {
      if (suppressed_ > 0) {
        std::fprintf(stderr, "[drive] ... %lld more %s in the last second\n",
                     static_cast<long long>(suppressed_), what_);
      }
      window_start_us_ = now_us;
      lines_ = 0;
      suppressed_ = 0;
    }
    if (lines_ < kLogLinesPerSecond) {
      ++lines_;
      return true;
    }
    ++suppressed_;
    return false;
  }

 private:
  const char* what_;
  std::int64_t window_start_us_ = 0;
  int lines_ = 0;
  std::int64_t suppressed_ = 0;
};
}  // namespace

struct CommandIntake::Impl {
  CommandLimits limits;
  DriveChannels channels;
  lcm::LCM* lcm;
  Sink sink;
  lcm::Subscription* subscription = nullptr;
  CommandGate gate{limits};
  std::int64_t last_accepted_seq = -1;
  CommandCounters counters;
  RateLimitedLog rejections{"commands rejected"};
  RateLimitedLog undecodable{"undecodable messages dropped"};

  Impl(const CommandLimits& l, DriveChannels c, lcm::LCM* m, Sink s)
      : limits(l), channels(std::move(c)), lcm(m), sink(std::move(s)) {}

  void Reply(std::int64_t seq, std::int8_t command, bool accepted, const std::string& reason) {
    if (!lcm) return;
    bldc_lcm::command_reply_t r{};
    r.utime = rt::RealtimeNowUs();
    r.seq = seq;
    r.command = command;
    r.accepted = accepted;
    r.reason = reason;
    lcm->publish(channels.command_reply, &r);
  }

  void Handle(const bldc_lcm::drive_command_t& msg, std::int64_t now_us) {
    ValidatedCommand v;
    if (std::string why = gate.Admit(msg, now_us); !why.empty()) {
      v.reason = std::move(why);
    } else {
      v = gate.Gate(ValidateCommand(msg, limits, last_accepted_seq), now_us);
    }
    if (v.accepted) {
      last_accepted_seq = msg.seq;
      if (v.action == CommandAction::kArm) {
        v.reason = fmt::format("armed for {} s", limits.arm_window_s);
      } else if (sink) {
        sink(v.command);
      }
    }
    Reply(msg.seq, msg.command, v.accepted, v.reason);
    if (!v.accepted && rejections.Admit(now_us)) {
      std::fprintf(stderr, "[drive] command %lld rejected: %s\n", static_cast<long long>(msg.seq),
                   v.reason.c_str());
    }
  }

  void HandleBytes(const void* data, std::size_t size, std::int64_t now_us) {
    ++counters.received;
    bldc_lcm::drive_command_t msg;
    const int used = size > static_cast<std::size_t>(INT32_MAX)
                         ? -1
                         : msg.decode(data, 0, static_cast<int>(size));
    if (used < 0) {
      ++counters.undecodable;
      if (undecodable.Admit(now_us)) {
        std::fprintf(stderr,
                     "[drive] undecodable message on %s (%zu bytes, not a drive_command_t) "
                     "dropped, %lld so far\n",
                     channels.command.c_str(), size, static_cast<long long>(counters.undecodable));
      }
      return;
    }
    Handle(msg, now_us);
  }
};

CommandIntake::CommandIntake(const CommandLimits& limits, const DriveChannels& channels,
                             lcm::LCM* lcm, Sink sink)
    : impl_(std::make_unique<Impl>(limits, channels, lcm, std::move(sink))) {
  if (!lcm) return;
  // LCM drops messages beyond a subscription's queue (30 by default) before they are handled;
  // a burst of commands must reach the gate, which answers every one (the rate limit says no).
  // Raw bytes, decoded in HandleBytes: LCM's typed subscribe prints an unbounded, uncounted
  // "error -1 decoding" line per undecodable message. A plain function with a context, not
  // LCM's member-function overload: g++ 12 miscompiles that overload's callback under
  // -fsanitize=vptr (part of the asan preset's -fsanitize=undefined) into a load through a
  // null pointer (tools/sanitizers/README.md).
  impl_->subscription = lcm->subscribeFunction(
      impl_->channels.command,
      +[](const lcm::ReceiveBuffer* rbuf, const std::string&, CommandIntake* self) {
        self->HandleBytes(rbuf->data, rbuf->data_size, rt::RealtimeNowUs());
      },
      this);
  impl_->subscription->setQueueCapacity(kCommandQueueCapacity);
}

CommandIntake::~CommandIntake() {
  if (impl_->lcm && impl_->subscription) impl_->lcm->unsubscribe(impl_->subscription);
}

void CommandIntake::Handle(const bldc_lcm::drive_command_t& msg, std::int64_t now_us) {
  try {
    impl_->Handle(msg, now_us);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[drive] command handling failed: %s\n", e.what());
  }
}

void CommandIntake::HandleBytes(const void* data, std::size_t size, std::int64_t now_us) {
  try {
    impl_->HandleBytes(data, size, now_us);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[drive] command handling failed: %s\n", e.what());
  }
}

CommandCounters CommandIntake::Counters() const noexcept { return impl_->counters; }

void CommandIntake::Add(const CycleRecord& r) {
  if (r.command_result != core::CommandResult::kRefusedInFault &&
      r.command_result != core::CommandResult::kRefusedImplausible) {
    return;
  }
  impl_->Reply(
      r.command_seq, 0, false,
      r.command_result == core::CommandResult::kRefusedInFault
          ? "refused by the control loop: the drive is in FAULT (clear_fault first)"
          : fmt::format("refused by the control loop: {}", core::ToString(r.plausibility)));
}

void CommandIntake::Poll() {
  if (!impl_->lcm) return;
  while (impl_->lcm->handleTimeout(0) > 0) {
  }
}

void CommandIntake::Wait(double timeout_s) {
  if (impl_->lcm) {
    impl_->lcm->handleTimeout(static_cast<int>(std::ceil(timeout_s * 1e3)));
  } else {
    std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
  }
}

}  // namespace bldc::server
