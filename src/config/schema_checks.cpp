#include "schema_checks.hpp"

#include <fmt/core.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace bldc::config::detail {

std::string CheckBound(const Bound& b, double v, std::string_view text) {
  switch (b.kind) {
    case Bound::Kind::kAny:
      return {};
    case Bound::Kind::kClosed:
      if (std::isfinite(v) && v >= b.lo && v <= b.hi) return {};
      return fmt::format("Value {} not in range {} to {}", text, b.lo, b.hi);
    case Bound::Kind::kPositive:
      if (std::isfinite(v) && v > 0.0) return {};
      return fmt::format("must be finite and > 0, got {}", text);
    case Bound::Kind::kNonNegative:
      if (std::isfinite(v) && v >= 0.0) return {};
      return fmt::format("must be finite and >= 0, got {}", text);
  }
  return {};
}

std::string DescribeBound(const Bound& b) {
  switch (b.kind) {
    case Bound::Kind::kAny:
      return {};
    case Bound::Kind::kClosed:
      return fmt::format("[{}, {}]", b.lo, b.hi);
    case Bound::Kind::kPositive:
      return "> 0";
    case Bound::Kind::kNonNegative:
      return ">= 0";
  }
  return {};
}

std::optional<std::vector<std::int64_t>> ParseIntList(std::string_view text) {
  std::vector<std::int64_t> out;
  while (true) {
    const auto comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size()) {
      return std::nullopt;
    }
    out.push_back(v);
    if (comma == std::string_view::npos) return out;
    text.remove_prefix(comma + 1);
  }
}

namespace {
bool ParseFinite(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(v);
}
}  // namespace

std::string ParseScheduleChange(const std::string& text, core::ParameterChange& change) {
  std::string bad = "'" + text;
  bad += "': expected PARAM:step:START_S:TO or PARAM:ramp:START_S:END_S:TO";
  std::vector<std::string> parts;
  for (std::size_t from = 0;;) {
    const auto colon = text.find(':', from);
    parts.push_back(text.substr(from, colon == std::string::npos ? colon : colon - from));
    if (colon == std::string::npos) break;
    from = colon + 1;
  }
  if (parts.size() < 4) return bad;
  const auto param = core::ParseScheduledParam(parts[0]);
  if (!param) return bad + " with PARAM one of Rs_Ohm, L_H, ep_Nm_A, J_kgm2, tau_load_Nm";
  const auto kind = core::ParseChangeKind(parts[1]);
  if (!kind) return bad + " (kind step or ramp)";
  const std::size_t want = *kind == core::ChangeKind::kRamp ? 5 : 4;
  if (parts.size() != want) return bad;
  core::ParameterChange c{*param, *kind, 0.0, 0.0, 0.0};
  if (!ParseFinite(parts[2], c.start_s)) return bad + " with a finite START_S";
  c.end_s = c.start_s;
  if (want == 5 && !ParseFinite(parts[3], c.end_s)) return bad + " with a finite END_S";
  if (!ParseFinite(parts[want - 1], c.to)) return bad + " with a finite TO";
  change = c;
  return {};
}

std::string ParseLoadStep(const std::string& text, LoadStep& step) {
  const std::string bad = "'" + text + "': expected T_S:TAU_NM";
  const auto colon = text.find(':');
  if (colon == std::string::npos) return bad + " (no ':')";
  const auto parse = ParseFinite;
  double t_s = 0.0;
  double tau_Nm = 0.0;
  if (!parse(text.substr(0, colon), t_s) || t_s < 0.0) return bad + " with a finite T_S >= 0";
  if (!parse(text.substr(colon + 1), tau_Nm)) return bad + " with a finite TAU_NM";
  step = LoadStep{t_s, tau_Nm};
  return {};
}

}  // namespace bldc::config::detail
