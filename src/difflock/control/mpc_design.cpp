// Design time of the one-step MPC: its condensed matrices (H, M, G_d) per configuration.
// The run-time step is in mpc.cpp (difflock::ecu).
#include "difflock/control/mpc.hpp"

namespace difflock::control {

namespace {

template <int N, class C>
void fill(C& c, const estimation::TransformedModel& m, const MpcTuning& t, double Ts) {
  estimation::validate_model(m);
  const Eigen::MatrixXd Bd = Ts * m.B_t;
  const Eigen::VectorXd q = map_weights(N, t.q[0], t.q[1], t.q[2]);
  Eigen::VectorXd r(kInputs);
  for (int i = 0; i < kInputs; ++i)
    r(i) = t.r[static_cast<std::size_t>(i)];
  const Eigen::MatrixXd M = Bd.transpose() * q.asDiagonal();
  c.M = M;
  c.H = M * Bd;
  c.H.diagonal() += r;
  c.G_d = Ts * m.G_t;
}

}  // namespace

MpcController::MpcController(const MpcTuning& tuning, const estimation::TransformedModel& open,
                             const estimation::TransformedModel& locked, double Ts_s) {
  fill<4>(c4_, open, tuning, Ts_s);
  fill<3>(c3_, locked, tuning, Ts_s);
}

}  // namespace difflock::control
