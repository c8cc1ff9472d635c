// Downstream use of an installed difflock: derive the 6x4 model with the IA locked and
// check one entry against the thesis closed form (2.12e). Exit 0 on success.
#include <cmath>
#include <cstdio>

#include "difflock/driveline/model.hpp"

int main() {
  namespace dl = difflock::driveline;
  const dl::Topology topo = dl::builtin_layout("6x4");
  const dl::DrivelineModel m = dl::derive_model(topo, dl::parse_locks(topo, "ia"), {});
  const double je_eqv = m.params.J_e * 3.42 * 3.42;
  const double delta = -1.0 / (je_eqv + 4.0 * m.params.J_w);  // (2.12e)
  const bool ok = m.n_states == 3 && std::abs(m.B(0, 3) - delta) < 1e-12 * std::abs(delta);
  std::printf("consumer: n_states %d, B(1, T_b3) %.17g, expected %.17g: %s\n", m.n_states,
              m.B(0, 3), delta, ok ? "ok" : "MISMATCH");
  return ok ? 0 : 1;
}
