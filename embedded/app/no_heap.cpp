// The image has no heap, and the link proves it: each allocation entry point is defined
// here as a function that calls a symbol which exists nowhere. The image is linked with
// --gc-sections, so a definition nobody calls is dropped with its reference, and a single
// call of malloc, operator new or __cxa_allocate_exception (from the core, Eigen, libstdc++
// or newlib) keeps it and fails the link with "undefined reference to
// `difflock_no_heap_<what>_was_linked'". scripts/embedded.sh provokes each once.
//
// The core's objects are never deleted (the ECU lives in static storage for the life of
// the program), but its virtual destructors still name operator delete, and LqrController's
// destructor names free (its design-side LqrDesign holds empty dynamic Eigen matrices).
// These are defined here so that newlib's allocator stays out: free of the null pointer
// does nothing, anything else cannot happen without an allocation and stops the program.
#include <cstddef>
#include <new>

#include "semihost.hpp"

extern "C" {
[[noreturn]] void difflock_no_heap_malloc_was_linked();
[[noreturn]] void difflock_no_heap_operator_new_was_linked();
[[noreturn]] void difflock_no_heap_cxa_allocate_exception_was_linked();
[[noreturn]] void difflock_no_heap_sbrk_was_linked();
}

namespace {
[[noreturn]] void heap_misuse() noexcept {
  difflock_embedded::semihost::print("difflock-ecu: free/delete of a non-null pointer\n");
  difflock_embedded::semihost::exit(4);
}
}  // namespace

extern "C" {
void* malloc(std::size_t) {
  difflock_no_heap_malloc_was_linked();
}
void* calloc(std::size_t, std::size_t) {
  difflock_no_heap_malloc_was_linked();
}
void* realloc(void*, std::size_t) {
  difflock_no_heap_malloc_was_linked();
}
void* _malloc_r(void*, std::size_t) {
  difflock_no_heap_malloc_was_linked();
}
void* _calloc_r(void*, std::size_t, std::size_t) {
  difflock_no_heap_malloc_was_linked();
}
void* _realloc_r(void*, void*, std::size_t) {
  difflock_no_heap_malloc_was_linked();
}
void* _sbrk(int) {
  difflock_no_heap_sbrk_was_linked();
}
void* __cxa_allocate_exception(std::size_t) noexcept {
  difflock_no_heap_cxa_allocate_exception_was_linked();
}
void free(void* p) {
  if (p != nullptr) heap_misuse();
}
void _free_r(void*, void* p) {
  if (p != nullptr) heap_misuse();
}
}

void* operator new(std::size_t) {
  difflock_no_heap_operator_new_was_linked();
}
void* operator new[](std::size_t) {
  difflock_no_heap_operator_new_was_linked();
}
void* operator new(std::size_t, const std::nothrow_t&) noexcept {
  difflock_no_heap_operator_new_was_linked();
}
void* operator new[](std::size_t, const std::nothrow_t&) noexcept {
  difflock_no_heap_operator_new_was_linked();
}
void* operator new(std::size_t, std::align_val_t) {
  difflock_no_heap_operator_new_was_linked();
}
void* operator new[](std::size_t, std::align_val_t) {
  difflock_no_heap_operator_new_was_linked();
}

void operator delete(void* p) noexcept {
  free(p);
}
void operator delete[](void* p) noexcept {
  free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  free(p);
}
