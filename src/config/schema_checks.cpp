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

std::string ParseLoadStep(const std::string& text, LoadStep& step) {
  const std::string bad = "'" + text + "': expected T_S:TAU_NM";
  const auto colon = text.find(':');
  if (colon == std::string::npos) return bad + " (no ':')";
  const auto parse = [](const std::string& s, double& v) {
    if (s.empty()) return false;
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s.c_str(), &end);
    return errno == 0 && end == s.c_str() + s.size() && std::isfinite(v);
  };
  double t_s = 0.0;
  double tau_Nm = 0.0;
  if (!parse(text.substr(0, colon), t_s) || t_s < 0.0) return bad + " with a finite T_S >= 0";
  if (!parse(text.substr(colon + 1), tau_Nm)) return bad + " with a finite TAU_NM";
  step = LoadStep{t_s, tau_Nm};
  return {};
}

}  // namespace bldc::config::detail
