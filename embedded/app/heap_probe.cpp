// Deliberately broken images that prove the no-heap guard (no_heap.cpp) is real: each
// allocates in one way, and its link must fail naming the way. Built only by
// scripts/embedded.sh, which expects the failure.
#include <cstdlib>
#include <new>

namespace {
// Stored through a volatile pointer: the compiler may elide an allocation nobody uses.
void* volatile sink = nullptr;
int provoke() {
#if defined(PROBE_malloc)
  sink = std::malloc(16);
#elif defined(PROBE_operator_new)
  sink = new int(1);
#elif defined(PROBE_cxa_allocate_exception)
  if (sink == nullptr) throw 1;
#endif
  return sink != nullptr;
}
// A static initializer: kept by the linker (.init_array), run before main.
const int provoked = provoke();
}  // namespace

int main(int, char**) {
  return provoked;
}
