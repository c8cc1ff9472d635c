// The libm functions the core calls, evaluated on one argument sweep on the target (newlib)
// and on the host (glibc); scripts/embedded.sh compares the bits. The replays exercise sin
// at one road grade only and exp at construction only, so this bounds the two libraries'
// difference over the ranges the core can see:
//   sin(x), x = grade_rad in [-0.5, 0.5] (a 55 % grade each way; tire_force_kf.cpp and
//           actuator_monitor.cpp, every tick);
//   exp(x), x = -Ts/lag in [-10, 0] (actuator_monitor.cpp, at construction).
// lround and sqrt are exact in both (IEEE 754 requires sqrt correctly rounded).
//   target: writes libm_target.bin in QEMU's working directory; host: libm_probe OUT
#include <cmath>
#include <cstdint>
#include <cstring>

#ifdef DIFFLOCK_EMBEDDED_TARGET
#include "semihost.hpp"
#else
#include <cstdio>
#endif

namespace {
constexpr int kPoints = 20001;
double sweep(double lo, double hi, int k) noexcept {
  return lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(kPoints - 1);
}
}  // namespace

int main(int argc, char** argv) {
#ifdef DIFFLOCK_EMBEDDED_TARGET
  (void)argc;
  (void)argv;
  const int fd = difflock_embedded::semihost::open("libm_target.bin", true);
  if (fd < 0) return 2;
  auto put = [&](double x) { return difflock_embedded::semihost::write(fd, &x, sizeof x); };
#else
  if (argc != 2) return 2;
  std::FILE* f = std::fopen(argv[1], "wb");
  if (f == nullptr) return 2;
  auto put = [&](double x) { return std::fwrite(&x, sizeof x, 1, f) == 1; };
#endif
  bool ok = true;
  for (int k = 0; k < kPoints; ++k)
    ok = put(std::sin(sweep(-0.5, 0.5, k))) && ok;
  for (int k = 0; k < kPoints; ++k)
    ok = put(std::exp(sweep(-10.0, 0.0, k))) && ok;
#ifdef DIFFLOCK_EMBEDDED_TARGET
  difflock_embedded::semihost::close(fd);
#else
  ok = std::fclose(f) == 0 && ok;
#endif
  return ok ? 0 : 1;
}
