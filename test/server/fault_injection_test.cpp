// Fault injection through the real process boundary: bldc-plant --inject drops, duplicates,
// delays and corrupts the emulator's Samples and puts NaN, spikes and stuck values into its
// measurements, in lockstep at a known period; bldc-drive must reach FAULT with the right reason
// within the stated bound, never command beyond the 200 V bus limit, and (with lcm-logger
// attached) the log of the faulted run holds every sample up to the fault.
//
// Bounds (lockstep, 100 µs, injection at period P = 3000, t = 0.3 s):
//   corrupt, nan, spike: the same sample (t ≤ 0.3 s + 1 period);
//   duplicate:           the next cycle (the copy answers the wrong command);
//   drop, delay > timeout: the newest good sample (P − 1), after waiting the reply timeout
//                        (wall clock, the drive's --lockstep-timeout-ms: 1 s here, see below);
//   stuck:               10 samples (the sample time is frozen too: counted in cycles).

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../support/child_process.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/drive_status_t.hpp"

namespace bldc {
namespace {

using test::ChildProcess;
constexpr std::int64_t kPeriod = 3000;
constexpr double kT = 0.3;    // time of the injected sample [s]
constexpr double kTs = 1e-4;  // period [s]
// The drive's lockstep reply timeout in every run (its default is 200 ms). Only the drop and
// delay tests are about it, and they are written against this value; for the others it is a
// wall-clock limit that is not under test, and a loaded machine breaks the default: with the
// TSan build and the two cores busy, a reply took over 200 ms (a feedback_timeout at cycles 400
// and 2210 of runs that should have faulted otherwise).
constexpr int kReplyTimeoutMs = 1000;

struct Outcome {  // NOLINT(bugprone-exception-escape): from the json member, noexcept in fact
  std::optional<int> exit;
  nlohmann::json summary;
  std::string log;
  std::string fault() const {
    return summary.contains("faults") && !summary["faults"].empty()
               ? summary["faults"][0]["name"].get<std::string>()
               : "none";
  }
  double fault_t_s() const { return summary["faults"][0]["t_s"].get<double>(); }
  /// The longest cycle [ms]: the Read that waited for a late or lost sample.
  double longest_cycle_ms() const {
    return summary["loop"]["compute_us"]["max"].get<double>() / 1e3;
  }
};

class FaultInjection : public ::testing::Test {
 protected:
  std::string Socket() const { return dir_.path() + "/plant.sock"; }

  Outcome Run(const std::string& inject, std::vector<std::string> drive_extra = {"--no-lcm"},
              std::vector<std::string> plant_extra = {"--no-lcm"}) {
    // The emulator's 500 ms lockstep watchdog is not under test here: a loaded machine (a
    // sanitizer build) stalls a process for longer, so it gets 5 s.
    // Stall absorbing off: every injected fault meets the safety nets (lockstep never absorbs;
    // the flag says so should a test here run in real time).
    std::vector<std::string> pa = {BLDC_PLANT_BIN,
                                   "--socket",
                                   Socket(),
                                   "--quiet",
                                   "--timing",
                                   "lockstep",
                                   "--no-noise",
                                   "--watchdog-ms",
                                   "5000",
                                   "--inject",
                                   inject,
                                   "--stall-absorb-periods",
                                   "0"};
    pa.insert(pa.end(), plant_extra.begin(), plant_extra.end());
    ChildProcess plant(pa, dir_.path() + "/plant.log");
    EXPECT_TRUE(test::WaitForPath(Socket(), 10.0));
    std::vector<std::string> da = {BLDC_DRIVE_BIN,
                                   "--socket",
                                   Socket(),
                                   "--timing",
                                   "lockstep",
                                   "--run",
                                   "paper",
                                   "--exit-when-done",
                                   "--exit-on-fault",
                                   "--summary",
                                   dir_.path() + "/summary.json",
                                   "--lockstep-timeout-ms",
                                   std::to_string(kReplyTimeoutMs)};
    da.insert(da.end(), drive_extra.begin(), drive_extra.end());
    ChildProcess drive(da, dir_.path() + "/drive.log");
    Outcome o;
    o.exit = drive.WaitExit(60.0);
    o.log = test::ReadFile(dir_.path() + "/drive.log");
    const std::string text = test::ReadFile(dir_.path() + "/summary.json");
    if (!text.empty()) o.summary = nlohmann::json::parse(text);
    plant.Signal(SIGTERM);
    plant.WaitExit(10.0);
    return o;
  }

  static void ExpectSafe(const Outcome& o, const std::string& fault) {
    EXPECT_EQ(o.exit, 1) << o.log;
    EXPECT_EQ(o.fault(), fault) << o.summary.dump(2);
    EXPECT_LE(o.summary["peaks"]["abs_u_V"].get<double>(), 200.0 + 1e-9);
  }

  test::TempDir dir_;
};

TEST_F(FaultInjection, ACorruptedSampleIsAProtocolErrorAtThatSample) {
  const Outcome o = Run("corrupt@3000");
  ExpectSafe(o, "protocol_error");
  EXPECT_NEAR(o.fault_t_s(), kT - kTs, 1.5 * kTs);  // the newest good sample is P − 1
}

TEST_F(FaultInjection, ADuplicatedSampleIsAProtocolErrorTheNextCycle) {
  const Outcome o = Run("duplicate@3000");
  ExpectSafe(o, "protocol_error");
  EXPECT_NEAR(o.fault_t_s(), kT, 1.5 * kTs);
}

// The drive waits the reply timeout for the lost sample, not less, and not the emulator's 5 s
// watchdog (which would end the link instead): the upper bound leaves 1 s for a loaded machine.
TEST_F(FaultInjection, ADroppedSampleIsAFeedbackTimeoutAfterTheReplyTimeout) {
  const Outcome o = Run("drop@3000");
  ExpectSafe(o, "feedback_timeout");
  EXPECT_NEAR(o.fault_t_s(), kT - kTs, 1.5 * kTs);
  EXPECT_GE(o.longest_cycle_ms(), kReplyTimeoutMs);
  EXPECT_LT(o.longest_cycle_ms(), kReplyTimeoutMs + 1000.0);
}

TEST_F(FaultInjection, ASampleLateBeyondTheReplyTimeoutIsAFeedbackTimeout) {
  const Outcome o = Run("delay@3000:" + std::to_string(2 * kReplyTimeoutMs));
  ExpectSafe(o, "feedback_timeout");
  EXPECT_NEAR(o.fault_t_s(), kT - kTs, 1.5 * kTs);  // the late one is not taken
  EXPECT_GE(o.longest_cycle_ms(), kReplyTimeoutMs);
}

TEST_F(FaultInjection, ASampleLateWithinTheReplyTimeoutIsNoFault) {
  const int delay_ms = kReplyTimeoutMs / 10;
  const Outcome o = Run("delay@3000:" + std::to_string(delay_ms));
  EXPECT_EQ(o.exit, 0) << o.log;
  EXPECT_EQ(o.fault(), "none");
  EXPECT_GE(o.longest_cycle_ms(), delay_ms);  // the sample was late: the drive waited for it
}

TEST_F(FaultInjection, ANanCurrentIsANonFiniteMeasurementAtThatSample) {
  const Outcome o = Run("nan@3000");
  ExpectSafe(o, "non_finite_measurement");
  EXPECT_NEAR(o.fault_t_s(), kT, 0.5 * kTs);
}

TEST_F(FaultInjection, ACurrentSpikeIsAnOverCurrentAtThatSample) {
  const Outcome o = Run("spike@3000:40");
  ExpectSafe(o, "over_current");
  EXPECT_NEAR(o.fault_t_s(), kT, 0.5 * kTs);
  EXPECT_GT(std::abs(o.summary["faults"][0]["value"].get<double>()), 15.0);
}

TEST_F(FaultInjection, AStuckMeasurementIsAStuckFaultAfterTenSamples) {
  const Outcome o = Run("stuck@3000");
  ExpectSafe(o, "stuck_measurement");
  // The drive's clock (the sample time) is frozen with the rest: the bound is in cycles.
  EXPECT_NEAR(o.fault_t_s(), kT, 0.5 * kTs);
  EXPECT_EQ(o.summary["faults"][0]["value"].get<double>(), 10.0);
}

// Publishes `marker` on a test channel every 50 ms until lcm-logger has written it to its log
// (up to timeout_s; false if it never did). The logger receives, queues and writes in order, so
// the marker in the log means the logger is subscribed, and has handled all that came before it.
bool LogMarker(lcm::LCM& lcm, const std::string& log_path, const std::string& marker,
               double timeout_s) {
  const std::string channel = "BLDC_TEST_MARKER";
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    lcm.publish(channel, marker.data(), static_cast<unsigned>(marker.size()));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    lcm::LogFile log(log_path, "r");
    if (!log.good()) continue;
    for (const lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
      if (ev->channel == channel && std::string(static_cast<const char*>(ev->data),
                                                static_cast<std::size_t>(ev->datalen)) == marker) {
        return true;
      }
    }
  }
  return false;
}

// The log of a faulted run: every sample up to the fault, none beyond the bus limit. Markers
// before and after the run (not fixed sleeps) make sure the logger saw all of it: a sample
// missing from the log is a sample lost, not one the logger had still to write.
TEST_F(FaultInjection, TheLogOfAFaultedRunHoldsEverySampleUpToTheFault) {
  const std::string url = "udpm://239.255.76.67:7698?ttl=0";
  const std::string log_path = dir_.path() + "/run.lcmlog";
  ChildProcess logger({BLDC_LCM_LOGGER, "--quiet", "--force",
                       "--lcm-url=" + url + "&recv_buf_size=4194304", log_path},
                      dir_.path() + "/logger.log");
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good()) << url;
  ASSERT_TRUE(LogMarker(lcm, log_path, "before the run", 30.0))
      << "lcm-logger logs nothing: " << test::ReadFile(dir_.path() + "/logger.log");
  const Outcome o = Run("nan@3000", {"--lcm-url", url}, {"--no-lcm"});
  ExpectSafe(o, "non_finite_measurement");
  ASSERT_TRUE(LogMarker(lcm, log_path, "after the run", 30.0));
  logger.Signal(SIGINT);
  logger.WaitExit(10.0);

  lcm::LogFile log(log_path, "r");
  ASSERT_TRUE(log.good()) << log_path;
  std::set<std::int64_t> seqs;
  double max_u = 0.0;
  bool fault_status = false;
  for (const lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
    if (ev->channel == "BLDC_DRIVE_SAMPLES") {
      bldc_lcm::drive_samples_t m;
      ASSERT_GE(m.decode(ev->data, 0, ev->datalen), 0);
      for (int k = 0; k < m.count; ++k) {
        seqs.insert(m.first_sequence + k);
        for (const double u : m.u_V[k]) max_u = std::max(max_u, std::abs(u));
      }
    } else if (ev->channel == "BLDC_DRIVE_STATUS") {
      bldc_lcm::drive_status_t m;
      ASSERT_GE(m.decode(ev->data, 0, ev->datalen), 0);
      fault_status = fault_status || m.fault_name == "non_finite_measurement";
    }
  }
  ASSERT_FALSE(seqs.empty());
  const std::int64_t first = *seqs.begin();
  const std::int64_t last = *seqs.rbegin();
  EXPECT_EQ(static_cast<std::int64_t>(seqs.size()), last - first + 1)
      << "samples missing from the log between " << first << " and " << last;
  EXPECT_EQ(static_cast<std::int64_t>(seqs.size()),
            o.summary["loop"]["samples_published"].get<std::int64_t>());
  EXPECT_GE(last, kPeriod - 1);  // every stepped sample up to the one before the NaN
  EXPECT_LE(max_u, 200.0 + 1e-9);
  EXPECT_TRUE(fault_status) << "the fault's status message is not in the log";
}

}  // namespace
}  // namespace bldc
