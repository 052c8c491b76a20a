#pragma once
/// The checks a schema key's value goes through, shared by the flag parser (on the flag's
/// text) and ValidateBench (on the file's value), so both say the same thing.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fields.hpp"

namespace bldc::config::detail {

/// "" when `value` is within `bound`, else the problem, naming the value as `text` spells it
/// ("Value 5 not in range 10 to 10000", "must be finite and > 0, got -0.7"). NaN fails every
/// bound but kAny.
std::string CheckBound(const Bound& bound, double value, std::string_view text);

/// The bound for a help line: "[10, 10000]", "> 0", ">= 0"; "" for kAny.
std::string DescribeBound(const Bound& bound);

/// "1,2,3" → {1, 2, 3}; nullopt unless it is integers separated by commas.
std::optional<std::vector<std::int64_t>> ParseIntList(std::string_view text);

/// "T_S:TAU_NM" (both finite, T_S >= 0) → step; "" on success, else the problem.
std::string ParseLoadStep(const std::string& text, LoadStep& step);

/// "PARAM:step:START_S:TO" or "PARAM:ramp:START_S:END_S:TO" → change (numbers finite; the
/// schedule's own rules are ValidateBench's); "" on success, else the problem.
std::string ParseScheduleChange(const std::string& text, core::ParameterChange& change);

}  // namespace bldc::config::detail
