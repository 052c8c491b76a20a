// Wake-up latency of bldc::rt::PeriodicTimer, measured the way cyclictest measures its own:
// the loop sleeps to absolute CLOCK_MONOTONIC deadlines and records woke − deadline. Prints
// one JSON object with the same keys as scripts/lib/cyclictest_percentiles.py so the two can be
// compared side by side. A plain main (not Google Benchmark): latency is a distribution, not a
// speed. Flags: --cpu N (-1 = no pinning) --priority N (0 = no SCHED_FIFO) --period-us N
// --loops N --no-mlock. --benchmark_* flags (passed by scripts/bench) are ignored. Refused RT
// settings are reported on stderr and in the JSON; the run still happens (exit 0).

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "bldc/rt/clock.hpp"
#include "bldc/rt/latency_histogram.hpp"
#include "bldc/rt/periodic_timer.hpp"
#include "bldc/rt/realtime_setup.hpp"

namespace {

struct Options {
  int cpu = 1;
  int priority = 80;
  long long period_us = 100;
  long long loops = 20000;
  bool lock_memory = true;
};

[[noreturn]] void Usage(const std::string& problem) {
  std::fprintf(stderr,
               "bench_periodic_timer: %s\n"
               "usage: bench_periodic_timer [--cpu N] [--priority N] [--period-us N] "
               "[--loops N] [--no-mlock]\n",
               problem.c_str());
  std::exit(2);
}

long long ParseInteger(const char* flag, const char* text, long long min_value) {
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || value < min_value) {
    Usage(std::string(flag) + " " + text + " is not an integer >= " + std::to_string(min_value));
  }
  return value;
}

Options ParseOptions(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag.rfind("--benchmark_", 0) == 0) continue;
    if (flag == "--no-mlock") {
      options.lock_memory = false;
      continue;
    }
    if (i + 1 >= argc) Usage("unknown flag or missing value: " + flag);
    const char* value = argv[++i];
    if (flag == "--cpu") {
      options.cpu = static_cast<int>(ParseInteger("--cpu", value, -1));
    } else if (flag == "--priority") {
      options.priority = static_cast<int>(ParseInteger("--priority", value, 0));
    } else if (flag == "--period-us") {
      options.period_us = ParseInteger("--period-us", value, 1);
    } else if (flag == "--loops") {
      options.loops = ParseInteger("--loops", value, 1);
    } else {
      Usage("unknown flag " + flag);
    }
  }
  return options;
}

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = ParseOptions(argc, argv);
  bldc::rt::RealtimeRequest request;
  request.priority = options.priority;
  request.cpu = options.cpu;
  request.lock_memory = options.lock_memory;
  // Allocated before mlockall and before the loop; nothing allocates inside the loop.
  auto histogram = std::make_unique<bldc::rt::LatencyHistogram>();
  const bldc::rt::RealtimeReport report = bldc::rt::ApplyRealtimeToThisThread(request);
  if (!report.problems.empty()) {
    std::fprintf(stderr, "bench_periodic_timer: warning: real-time set-up incomplete:\n%s",
                 report.problems.c_str());
  }

  const std::int64_t period_ns = options.period_us * bldc::rt::kNsPerUs;
  bldc::rt::PeriodicTimer timer(period_ns);
  timer.Start(bldc::rt::MonotonicNowNs() + period_ns);
  for (long long i = 0; i < options.loops; ++i) histogram->Add(timer.WaitNext().latency_ns);

  std::printf(
      "{\"source\": \"bldc::rt::PeriodicTimer\", \"period_us\": %lld, \"loops\": %lld, "
      "\"cpu\": %d, \"priority\": %d, \"realtime_granted\": %s, \"realtime_problems\": %s, "
      "\"samples\": %lld, \"p50_us\": %.1f, \"p99_us\": %.1f, \"p99_9_us\": %.1f, "
      "\"max_us\": %.1f, \"mean_us\": %.2f, \"overruns\": %lld, \"missed_slots\": %lld}\n",
      options.period_us, options.loops, options.cpu, options.priority,
      report.AllGranted(request) ? "true" : "false", JsonString(report.problems).c_str(),
      static_cast<long long>(histogram->Count()), histogram->PercentileUs(50.0),
      histogram->PercentileUs(99.0), histogram->PercentileUs(99.9), histogram->MaxUs(),
      histogram->MeanUs(), static_cast<long long>(timer.overruns()),
      static_cast<long long>(timer.missed_slots()));
  return 0;
}
