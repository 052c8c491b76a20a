#include "bldc/server/command_intake.hpp"

#include <fmt/core.h>

#include <chrono>
#include <cmath>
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
/// Rejections logged per second at most; the rest are counted in one line.
constexpr int kLogLinesPerSecond = 5;
}  // namespace

struct CommandIntake::Impl {
  CommandLimits limits;
  DriveChannels channels;
  lcm::LCM* lcm;
  Sink sink;
  lcm::Subscription* subscription = nullptr;
  CommandGate gate{limits};
  std::int64_t last_accepted_seq = -1;
  std::int64_t log_window_start_us = 0;
  int log_lines = 0;
  std::int64_t log_suppressed = 0;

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

  /// A flood of bad commands must not become a flood on stderr.
  void LogRejection(std::int64_t seq, const std::string& reason, std::int64_t now_us) {
    if (now_us - log_window_start_us >= 1'000'000) {
      if (log_suppressed > 0) {
        std::fprintf(stderr, "[drive] ... %lld more commands rejected in the last second\n",
                     static_cast<long long>(log_suppressed));
      }
      log_window_start_us = now_us;
      log_lines = 0;
      log_suppressed = 0;
    }
    if (log_lines < kLogLinesPerSecond) {
      ++log_lines;
      std::fprintf(stderr, "[drive] command %lld rejected: %s\n", static_cast<long long>(seq),
                   reason.c_str());
    } else {
      ++log_suppressed;
    }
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
    if (!v.accepted) LogRejection(msg.seq, v.reason, now_us);
  }
};

CommandIntake::CommandIntake(const CommandLimits& limits, const DriveChannels& channels,
                             lcm::LCM* lcm, Sink sink)
    : impl_(std::make_unique<Impl>(limits, channels, lcm, std::move(sink))) {
  if (!lcm) return;
  // LCM drops messages beyond a subscription's queue (30 by default) before they are handled;
  // a burst of commands must reach the gate, which answers every one (the rate limit says no).
  // A lambda, not LCM's member-function overload: g++ 12 miscompiles that overload's callback
  // under -fsanitize=vptr (part of the asan preset's -fsanitize=undefined) into a load through
  // a null pointer (tools/sanitizers/README.md).
  impl_->subscription = lcm->subscribe<bldc_lcm::drive_command_t>(
      impl_->channels.command,
      [this](const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::drive_command_t* msg) {
        Handle(*msg, rt::RealtimeNowUs());
      });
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
