// Counts heap allocations in the test executable. See difflock/test/alloc_counter.hpp.
//
// Two mechanisms, chosen at compile time:
// - Plain builds replace glibc's allocation entry points with counting wrappers that forward
//   to glibc's internal-but-exported __libc_* functions, so no dlsym bootstrapping (which
//   itself allocates) is needed.
// - AddressSanitizer builds cannot do that: ASan owns malloc/free itself (its interceptors
//   would be shadowed, losing every heap check, or the link would clash). There the
//   sanitizer runtime's own allocation hooks (__sanitizer_install_malloc_and_free_hooks)
//   count the same events: every malloc/calloc/realloc/memalign/aligned_alloc/
//   posix_memalign/valloc and every operator new reaches ASan's allocator, which calls them.

#include "difflock/test/alloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__)
#define DIFFLOCK_ALLOC_COUNTER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DIFFLOCK_ALLOC_COUNTER_ASAN 1
#endif
#endif

#if defined(DIFFLOCK_ALLOC_COUNTER_ASAN)
#include <sanitizer/allocator_interface.h>
#else
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void __libc_free(void* ptr);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
}
#endif

namespace {
std::atomic<std::int64_t> g_allocations{0};
std::atomic<std::int64_t> g_deallocations{0};

inline void note_allocation() noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
}
inline void note_free(const void* p) noexcept {
  if (p != nullptr) g_deallocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if defined(DIFFLOCK_ALLOC_COUNTER_ASAN)
namespace {
void asan_malloc_hook(const volatile void* /*ptr*/, std::size_t /*size*/) {
  note_allocation();
}
void asan_free_hook(const volatile void* ptr) {
  note_free(const_cast<const void*>(ptr));
}
// Installed during static initialization, before main() and so before any test measures.
[[maybe_unused]] const int g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(asan_malloc_hook, asan_free_hook);
}  // namespace
#else
// The exception specifications match glibc's declarations (__THROW is noexcept in C++).
extern "C" {
void* malloc(std::size_t size) noexcept {
  note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  note_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, std::size_t size) noexcept {
  if (size != 0) note_allocation();
  if (size == 0 || ptr == nullptr) note_free(ptr);
  return __libc_realloc(ptr, size);
}
void free(void* ptr) noexcept {
  note_free(ptr);
  __libc_free(ptr);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  note_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  note_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  note_allocation();
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) noexcept {
  note_allocation();
  return __libc_valloc(size);
}
}

#endif  // DIFFLOCK_ALLOC_COUNTER_ASAN

namespace difflock::test {

AllocationCounter::AllocationCounter() noexcept
    : start_allocations_(total_allocations()), start_deallocations_(total_deallocations()) {}

std::int64_t AllocationCounter::count() const noexcept {
  return total_allocations() - start_allocations_;
}

std::int64_t AllocationCounter::deallocations() const noexcept {
  return total_deallocations() - start_deallocations_;
}

void AllocationCounter::reset() noexcept {
  start_allocations_ = total_allocations();
  start_deallocations_ = total_deallocations();
}

std::int64_t total_allocations() noexcept {
  return g_allocations.load(std::memory_order_relaxed);
}
std::int64_t total_deallocations() noexcept {
  return g_deallocations.load(std::memory_order_relaxed);
}

bool allocation_counting_active() noexcept {
  const std::int64_t before = total_allocations();
  // volatile keeps the compiler from eliding the malloc/free pair.
  void* volatile p = std::malloc(16);
  std::free(p);
  return total_allocations() > before;
}

void eigen_assert_failure(const char* condition, const char* file, int line) noexcept {
  std::fprintf(stderr, "Eigen assertion failed: %s at %s:%d\n", condition, file, line);
  std::abort();
}

}  // namespace difflock::test
