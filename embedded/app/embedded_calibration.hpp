#pragma once
// The calibration compiled into the image: difflock_pil_record (embedded/host) writes one
// calibration as a C++ source of constant arrays (flash) and one function that fills a
// Calibration from them. The ECU on the target never parses JSON; its calibration is part
// of the image, as an ECU's is.
#include <Eigen/Core>

#include "difflock/control/calibration.hpp"

namespace difflock_embedded {

/// Fills `c` (a default-constructed Calibration) with the image's calibration.
void load_calibration(difflock::control::Calibration& c) noexcept;
/// Where it came from ("split-mu/smc").
const char* calibration_name() noexcept;

/// A matrix from its row-major constant array.
template <int R, int C>
inline void load(Eigen::Matrix<double, R, C>& m, const double (&rows)[R * C]) noexcept {
  for (int i = 0; i < R; ++i)
    for (int k = 0; k < C; ++k)
      m(i, k) = rows[i * C + k];
}

}  // namespace difflock_embedded
