#pragma once
/// The first tier of errors: a defect (a broken invariant, a precondition the caller had to
/// meet) aborts with file and line. Bad input at start-up is reported and exits non-zero
/// instead; the real-time path returns a status or latches a fault for what can happen at
/// run time. Both macros are always on (NDEBUG or not), noexcept and allocation-free, so they
/// may sit on the real-time path. Header-only with the standard library alone: any layer may use
/// it.

#include <cstdio>
#include <cstdlib>
#include <optional>

namespace bldc::core::internal {

/// Writes "file:line: check failed: condition: message" to stderr ("file:line: message"
/// when condition is nullptr) and aborts. Use it through BLDC_CHECK / BLDC_ABORT.
[[noreturn]] inline void AbortWithMessage(const char* file, int line, const char* condition,
                                          const char* message) noexcept {
  if (condition != nullptr) {
    std::fprintf(stderr, "%s:%d: check failed: %s: %s\n", file, line, condition, message);
  } else {
    std::fprintf(stderr, "%s:%d: %s\n", file, line, message);
  }
  std::abort();
}

}  // namespace bldc::core::internal

/// Aborts with file, line, the condition's text and `message` (a `const char*`, evaluated only
/// when the check fails) unless `condition` holds. For defects only, never for input.
#define BLDC_CHECK(condition, message)                                                     \
  do {                                                                                     \
    if (!(condition)) [[unlikely]] {                                                       \
      ::bldc::core::internal::AbortWithMessage(__FILE__, __LINE__, #condition, (message)); \
    }                                                                                      \
  } while (false)

/// Aborts with file, line and `message` (a `const char*`): for a branch a defect alone reaches.
#define BLDC_ABORT(message) \
  ::bldc::core::internal::AbortWithMessage(__FILE__, __LINE__, nullptr, (message))

namespace bldc::core {

/// The value of `v`, which only a defect leaves empty (e.g. the parse of a choice the
/// configuration schema already checked); aborts with `message` otherwise.
template <typename T>
T ValueOrAbort(const std::optional<T>& v, const char* message) noexcept {
  if (!v.has_value()) [[unlikely]] {
    BLDC_ABORT(message);
  }
  return *v;
}

}  // namespace bldc::core
