// Commands over LCM to a running bldc-drive (lockstep against bldc-plant): every bad command is
// rejected with a published reason and never acted on; good ones move the state machine.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "../support/child_process.hpp"
#include "bldc_lcm/command_reply_t.hpp"
#include "bldc_lcm/drive_command_t.hpp"
#include "bldc_lcm/drive_status_t.hpp"

namespace bldc {
namespace {

using Cmd = bldc_lcm::drive_command_t;

// A port of its own, so that a concurrent run on the default port cannot interfere.
constexpr const char* kUrl = "udpm://239.255.76.67:7691?ttl=0";

class LcmCommands : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(lcm_.good());
    // Lambdas, not LCM's member-function overload with &LcmCommands::OnReply: g++ 12
    // miscompiles its callback under -fsanitize=vptr (tools/sanitizers/README.md).
    lcm_.subscribe<bldc_lcm::command_reply_t>(
            "BLDC_DRIVE_COMMAND_REPLY",
            [this](const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                   const bldc_lcm::command_reply_t* m) { OnReply(rbuf, channel, m); })
        ->setQueueCapacity(1000);  // the flood's 50 replies arrive before they are handled
    lcm_.subscribe<bldc_lcm::drive_status_t>(
        "BLDC_DRIVE_STATUS",
        [this](const lcm::ReceiveBuffer* rbuf, const std::string& channel,
               const bldc_lcm::drive_status_t* m) { OnStatus(rbuf, channel, m); });
    const std::string sock = dir_.path() + "/plant.sock";
    plant_ = std::make_unique<test::ChildProcess>(
        std::vector<std::string>{BLDC_PLANT_BIN, "--socket", sock, "--no-lcm", "--quiet",
                                 "--timing", "lockstep", "--no-noise"},
        dir_.path() + "/plant.log");
    ASSERT_TRUE(test::WaitForPath(sock, 10.0));
    drive_ = std::make_unique<test::ChildProcess>(
        std::vector<std::string>{BLDC_DRIVE_BIN, "--socket", sock, "--timing", "lockstep",
                                 "--lcm-url", kUrl, "--summary", SummaryPath()},
        dir_.path() + "/drive.log");
    ASSERT_TRUE(WaitFor([&] { return status_.has_value(); }, 10.0)) << Log();
  }

  void OnReply(const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::command_reply_t* m) {
    replies_.push_back(*m);
  }
  void OnStatus(const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::drive_status_t* m) {
    status_ = *m;
  }

  template <typename Pred>
  bool WaitFor(Pred pred, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!pred()) {
      if (std::chrono::steady_clock::now() > end) return false;
      lcm_.handleTimeout(10);
    }
    return true;
  }

  /// Sends a command and waits for its reply (the first reply with that seq).
  std::optional<bldc_lcm::command_reply_t> Send(Cmd c, bool stamp_now = true) {
    if (stamp_now) c.utime = NowUs();
    const std::size_t before = replies_.size();
    lcm_.publish("BLDC_DRIVE_COMMAND", &c);
    std::optional<bldc_lcm::command_reply_t> found;
    WaitFor(
        [&] {
          for (std::size_t k = before; k < replies_.size() && !found; ++k) {
            if (replies_[k].seq == c.seq) found = replies_[k];
          }
          return found.has_value();
        },
        5.0);
    return found;
  }

  static std::int64_t NowUs() {
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
  }

  static Cmd Make(std::int8_t command, std::int64_t seq) {
    Cmd c{};
    c.command = command;
    c.seq = seq;
    return c;
  }

  std::string Log() const { return test::ReadFile(dir_.path() + "/drive.log"); }
  std::string SummaryPath() const { return dir_.path() + "/summary.json"; }

  test::TempDir dir_;
  lcm::LCM lcm_{kUrl};
  std::unique_ptr<test::ChildProcess> plant_, drive_;
  std::vector<bldc_lcm::command_reply_t> replies_;
  std::optional<bldc_lcm::drive_status_t> status_;
};

TEST_F(LcmCommands, BadCommandsAreRejectedWithAReasonAndGoodOnesDriveTheStateMachine) {
  EXPECT_EQ(status_->mode, 0);  // IDLE

  auto r = Send(Make(77, 1));
  ASSERT_TRUE(r) << Log();
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("unknown command"), std::string::npos);

  Cmd bad = Make(Cmd::START_IDENTIFICATION, 2);
  bad.identification_s = std::nan("");
  r = Send(bad);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("identification_s"), std::string::npos);

  Cmd fast = Make(Cmd::SET_REFERENCE, 3);
  fast.reference_kind = Cmd::REFERENCE_CONSTANT;
  fast.omega_ref_rad_s = 5000.0;
  r = Send(fast);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);

  r = Send(Make(Cmd::START_CONTROL, 4));  // not armed
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("not armed"), std::string::npos) << r->reason;

  Cmd start = Make(Cmd::START_IDENTIFICATION, 5);
  start.identification_s = 0.05;
  start.control_s = 0.0;
  r = Send(start);  // not armed: energising commands are refused
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("not armed"), std::string::npos) << r->reason;
  EXPECT_EQ(status_->mode, 0);

  r = Send(Make(Cmd::ARM, 6), /*stamp_now=*/false);  // utime 0: decades old, a replay
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("expired"), std::string::npos) << r->reason;

  r = Send(Make(Cmd::ARM, 7));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->accepted) << r->reason;
  // Control before identification: valid on its face, refused by the loop, state unchanged.
  r = Send(Make(Cmd::START_CONTROL, 8));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->accepted);
  EXPECT_TRUE(WaitFor(
      [&] {
        for (const auto& x : replies_) {
          if (x.seq == 8 && !x.accepted) return true;
        }
        return false;
      },
      5.0));
  EXPECT_EQ(status_->mode, 0);

  start.seq = 9;
  r = Send(start);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->accepted) << r->reason;
  EXPECT_TRUE(WaitFor([&] { return status_->mode == 2; }, 10.0)) << Log();  // CONTROL

  r = Send(Make(Cmd::STOP, 9));  // replayed seq
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);
  EXPECT_EQ(status_->mode, 2);

  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // refill the rate limit
  r = Send(Make(Cmd::DISARM, 10));                              // disarming stops the motor
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->accepted);
  EXPECT_TRUE(WaitFor([&] { return status_->mode == 0; }, 10.0));
  EXPECT_EQ(status_->last_applied_command_seq, 10);

  // A flood: the rate limit (20/s, bursts of 10) refuses most of 50 commands sent at once.
  int rate_limited = 0;
  const std::size_t before = replies_.size();
  for (int k = 0; k < 50; ++k) {
    Cmd c = Make(Cmd::STOP, 100 + k);
    c.utime = NowUs();
    lcm_.publish("BLDC_DRIVE_COMMAND", &c);
  }
  ASSERT_TRUE(WaitFor([&] { return replies_.size() >= before + 50; }, 10.0))
      << replies_.size() - before << " replies to 50 commands";
  for (std::size_t k = before; k < replies_.size(); ++k) {
    if (replies_[k].reason.find("rate limit") != std::string::npos) ++rate_limited;
  }
  // The bucket admits its burst (10) plus 20/s over the time the drive took to handle them.
  const double span_s = static_cast<double>(replies_.back().utime - replies_[before].utime) * 1e-6;
  const int admitted = 50 - rate_limited;
  EXPECT_LE(admitted, 10 + static_cast<int>(20.0 * span_s) + 1)
      << rate_limited << " of 50 rate-limited over " << span_s << " s";
  EXPECT_GT(rate_limited, 0);

  drive_->Signal(SIGTERM);
  EXPECT_EQ(drive_->WaitExit(10.0), 0) << Log();
}

TEST_F(LcmCommands, UndecodableMessagesAreCountedDroppedAndLoggedAtMostAFewTimesASecond) {
  // 50 messages that are no drive_command_t: garbage, and a command truncated by one byte.
  bldc_lcm::drive_command_t c = Make(Cmd::STOP, 1);
  std::vector<std::uint8_t> truncated(static_cast<std::size_t>(c.getEncodedSize()));
  c.encode(truncated.data(), 0, static_cast<int>(truncated.size()));
  truncated.pop_back();
  for (int k = 0; k < 49; ++k) {
    const std::uint8_t garbage[16] = {0xde, 0xad, 0xbe, 0xef, static_cast<std::uint8_t>(k)};
    lcm_.publish("BLDC_DRIVE_COMMAND", garbage, sizeof garbage);
  }
  lcm_.publish("BLDC_DRIVE_COMMAND", truncated.data(), static_cast<unsigned>(truncated.size()));
  ASSERT_TRUE(WaitFor([&] { return status_->commands_undecodable == 50; }, 10.0))
      << status_->commands_undecodable << " undecodable counted\n"
      << Log();
  EXPECT_EQ(status_->commands_received, 50);
  EXPECT_TRUE(replies_.empty());  // nothing to answer: no seq
  // A good command still goes through and is counted as received, not as undecodable.
  const auto r = Send(Make(Cmd::ARM, 2));
  ASSERT_TRUE(r) << Log();
  EXPECT_TRUE(r->accepted) << r->reason;
  EXPECT_TRUE(WaitFor([&] { return status_->commands_received == 51; }, 5.0));
  EXPECT_EQ(status_->commands_undecodable, 50);

  drive_->Signal(SIGTERM);
  ASSERT_EQ(drive_->WaitExit(10.0), 0) << Log();
  const std::string log = Log();
  EXPECT_EQ(log.find("error -1 decoding"), std::string::npos) << log;  // LCM's own line
  std::size_t lines = 0;
  for (std::size_t at = log.find("undecodable message"); at != std::string::npos;
       at = log.find("undecodable message", at + 1)) {
    ++lines;
  }
  EXPECT_GE(lines, 1u) << log;
  EXPECT_LE(lines, 10u) << log;  // 5 a second; the 50 arrive within a second or two
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(SummaryPath()));
  EXPECT_EQ(summary["commands"]["undecodable"], 50);
  EXPECT_EQ(summary["commands"]["received"], 51);
}

}  // namespace
}  // namespace bldc
