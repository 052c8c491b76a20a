#pragma once
/// Helpers shared by the fuzz targets: an invariant check that aborts (so libFuzzer and the
/// corpus replay both report it with the input), and a reader that turns the fuzzer's bytes
/// into values and returns zeros once they run out (every input is a valid one).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <type_traits>

/// Aborts with file, line and the failed condition: an invariant of the code under test broke.
#define BLDC_FUZZ_CHECK(cond)                                                                \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)

/// Aborts unconditionally: a state the code under test must never reach.
#define BLDC_FUZZ_FAIL(what)                                                              \
  do {                                                                                    \
    std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, what); \
    std::abort();                                                                         \
  } while (false)

namespace bldc::fuzz {

class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}

  /// The next sizeof(T) bytes as a T (little-endian host); zero-filled past the end.
  template <typename T>
  T Take() noexcept {
    static_assert(std::is_trivially_copyable_v<T>);
    unsigned char raw[sizeof(T)] = {};
    const std::size_t n = sizeof(T) < Remaining() ? sizeof(T) : Remaining();
    if (n > 0) std::memcpy(raw, data_ + at_, n);
    at_ += n;
    T v;
    std::memcpy(&v, raw, sizeof(T));
    return v;
  }
  /// Copies up to n bytes into out; returns how many were copied.
  std::size_t TakeBytes(void* out, std::size_t n) noexcept {
    const std::size_t k = n < Remaining() ? n : Remaining();
    if (k > 0) std::memcpy(out, data_ + at_, k);
    at_ += k;
    return k;
  }
  std::size_t Remaining() const noexcept { return size_ - at_; }
  bool Empty() const noexcept { return at_ >= size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

}  // namespace bldc::fuzz
