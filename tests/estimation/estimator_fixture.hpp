#pragma once
// The default 6x4 truck's transformed estimator models (IA open and locked) and the ECU
// period, shared by the estimator tests.

#include "difflock/estimation/model.hpp"

namespace difflock::estimation::test_support {

inline constexpr double kTs = 0.01;  ///< ECU period, s

struct Fixture {
  VehicleParams p;
  TransformedModel open = derived_six_by_four_model(p, false);
  TransformedModel locked = derived_six_by_four_model(p, true);
};

}  // namespace difflock::estimation::test_support
