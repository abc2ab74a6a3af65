#include "tests/support/alloc_counter.hpp"

#include <Eigen/Core>
#include <atomic>
#include <cstdlib>
#include <new>

namespace {
// Armed per thread: the guard counts what the code under test does on its own thread, not what
// other threads of the test (a simulator's bus nodes, say) allocate at the same time.
thread_local bool t_armed = false;
std::atomic<std::size_t> g_count{0};

bool armed() { return t_armed; }
void note_allocation() {
  if (armed()) g_count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if !defined(NEEDLE_SANITIZER_BUILD) && defined(__GLIBC__)
// glibc exports its allocator under __libc_* names; wrapping them counts every C allocation.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void __libc_free(void* ptr);

void* malloc(std::size_t size) {
  note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  note_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* ptr, std::size_t size) {
  note_allocation();
  return __libc_realloc(ptr, size);
}
void free(void* ptr) { __libc_free(ptr); }
}
#define NEEDLE_COUNTS_MALLOC 1
#else
#define NEEDLE_COUNTS_MALLOC 0
#endif

// Counted operator new; memory comes from std::malloc so delete can use std::free.
namespace {
void* counted_new(std::size_t size) {
  note_allocation();
  const bool malloc_counted = NEEDLE_COUNTS_MALLOC != 0;
  const bool was_armed = armed();
  // Do not count the same allocation twice when malloc is counted too.
  if (malloc_counted && was_armed) g_count.fetch_sub(1, std::memory_order_relaxed);
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  note_allocation();
  if (NEEDLE_COUNTS_MALLOC != 0 && armed()) g_count.fetch_sub(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace needle::test {

std::size_t allocation_count() { return g_count.load(); }
bool counts_malloc() { return NEEDLE_COUNTS_MALLOC != 0; }

AllocationGuard::AllocationGuard() {
  g_count.store(0);
  t_armed = true;
  Eigen::internal::set_is_malloc_allowed(false);
}

AllocationGuard::~AllocationGuard() {
  Eigen::internal::set_is_malloc_allowed(true);
  t_armed = false;
}

std::size_t AllocationGuard::count() const { return g_count.load(); }

}  // namespace needle::test
