#pragma once
/// What the log readers share (private to bldc_replay): opening a drive's log with the checks
/// every reader makes, decoding one event with a message that names it, and one drive sample
/// out of a drive_samples_t batch.

#include <fmt/core.h>

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bldc/core/identified_params.hpp"
#include "bldc/replay/logged_sample.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"

namespace bldc::replay::detail {

/// Opens `path` as an LCM log. Throws std::runtime_error naming the file when it does not
/// exist, is empty or is not a log.
std::unique_ptr<lcm::LogFile> OpenLog(const std::string& path);

/// Decodes one event as M; throws std::runtime_error naming the file, event and channel when
/// it does not decode (a log of other message types).
template <typename M>
M Decode(const lcm::LogEvent& ev, const std::string& path, const char* type) {
  M msg;
  if (msg.decode(ev.data, 0, ev.datalen) < 0) {
    throw std::runtime_error(fmt::format(
        "{}: event {} on {} does not decode as bldc_lcm::{} (a log of other message types?)", path,
        ev.eventnum, ev.channel, type));
  }
  return msg;
}

/// Sample n (< m.count) of a batch.
LoggedSample SampleOf(const bldc_lcm::drive_samples_t& m, int n);

/// The estimate fields of an identified_params_t (algebraic or output-error).
core::IdentifiedParams EstimateOf(const bldc_lcm::identified_params_t& m);

/// The error for a log without `samples_channel`, listing the channels it has (`channels`:
/// name → events).
std::runtime_error NoSamples(const std::string& path, const std::string& samples_channel,
                             const std::map<std::string, std::int64_t>& channels);

/// The median of `steps` [s] (0 when empty): the logged period.
double MedianStep(std::vector<double> steps);

/// Periods missing between consecutive samples (a t_s step over 1.5 periods counts as its
/// periods less one): samples the drive never got, or messages the log lost.
std::int64_t MissingPeriods(const std::vector<LoggedSample>& samples, double period_s);

}  // namespace bldc::replay::detail
