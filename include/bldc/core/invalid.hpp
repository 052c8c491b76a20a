#pragma once
/// What a configuration validator refused: the field it refers to, as a path in the validated
/// struct ("excitation.amplitude_V"), and the problem ("must be > 0, got 0"). The field is
/// data, so a caller maps it to its own name for the value (a configuration key, a flag)
/// without reading the text.

#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace bldc::core {

class Invalid {
 public:
  /// Valid: nothing refused.
  Invalid() = default;
  Invalid(std::string field, std::string problem)
      : field_(std::move(field)), problem_(std::move(problem)) {}

  /// True when nothing was refused.
  bool empty() const noexcept { return field_.empty(); }
  explicit operator bool() const noexcept { return !empty(); }
  const std::string& field() const noexcept { return field_; }
  const std::string& problem() const noexcept { return problem_; }
  /// "field problem", e.g. "excitation.amplitude_V must be > 0, got 0"; "" when valid.
  std::string Message() const { return empty() ? std::string() : field_ + " " + problem_; }
  /// The same refusal one level up: "parent." + field.
  Invalid Within(std::string_view parent) const {
    return empty() ? Invalid() : Invalid(std::string(parent) + "." + field_, problem_);
  }

 private:
  std::string field_;
  std::string problem_;
};

/// Builds an Invalid whose problem is the streamed values: Refuse("period_s", "must be > 0,
/// got ", v).
template <class... Parts>
Invalid Refuse(std::string field, const Parts&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return Invalid(std::move(field), os.str());
}

}  // namespace bldc::core
