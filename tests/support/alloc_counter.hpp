#pragma once
// Counts heap allocations made by the arming thread while armed (other threads of the test,
// e.g. the simulator's bus nodes, are not counted). Linking needle_test_support
// replaces the global operator new/delete and (outside sanitizer builds) malloc/calloc/
// realloc/free, so both C++ and C allocations are seen, in release builds too.
#include <cstddef>

namespace needle::test {

// Allocations (new, new[], malloc, calloc, realloc) counted since the last arm().
std::size_t allocation_count();

// True when malloc/calloc/realloc are counted as well as operator new (not in sanitizer builds).
bool counts_malloc();

// Arms the counter and forbids Eigen heap use (EIGEN_RUNTIME_NO_MALLOC) for its lifetime.
class AllocationGuard {
 public:
  AllocationGuard();
  ~AllocationGuard();
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;
  // Allocations seen since construction.
  std::size_t count() const;
};

}  // namespace needle::test
