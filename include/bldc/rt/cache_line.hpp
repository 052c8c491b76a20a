#pragma once
/// The cache-line size that keeps data written by different threads apart.

#include <cstddef>

namespace bldc::rt {

/// Cache-line size assumed for padding [bytes] (x86-64 and most ARM64 cores).
/// std::hardware_destructive_interference_size is avoided: GCC warns that it may change between
/// compiler versions and flags, which would silently change the layout of these classes.
inline constexpr std::size_t kCacheLineBytes = 64;

}  // namespace bldc::rt
