#pragma once
/// Counts heap allocations made by this process (global operator new is replaced in
/// alloc_counter.cpp), the way Drake's LimitMalloc proves a code path does not allocate.

#include <cstddef>

namespace bldc::test {

/// Number of operator new calls since program start (all threads).
std::size_t AllocationCount() noexcept;

/// Counts the allocations made during its lifetime.
class AllocationScope {
 public:
  AllocationScope() noexcept : start_(AllocationCount()) {}
  std::size_t allocations() const noexcept { return AllocationCount() - start_; }

 private:
  std::size_t start_;
};

}  // namespace bldc::test
