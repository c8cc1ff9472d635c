// Design time of the horizon MPC with actuator dynamics: the condensed QP (dynamic Eigen,
// may throw). The run-time step is in mpc_act.cpp (difflock::ecu).
#include "difflock/control/mpc_act.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "difflock/common/error.hpp"

namespace difflock::control {

namespace {

[[noreturn]] void bad(const std::string& key, const std::string& what) {
  throw InputError(InputLocation{"<controller design>", 0, key}, what);
}

/// Dead time in whole ECU ticks (nearest), within the delay chain.
int delay_ticks(double dead_time_s, double Ts, const char* key) {
  if (!(std::isfinite(dead_time_s) && dead_time_s >= 0.0)) bad(key, "must be a time >= 0");
  const double ticks = std::round(dead_time_s / Ts);
  if (ticks > kMpcActMaxDelay)
    bad(key,
        "longer than mpc_act's delay chain of " + std::to_string(kMpcActMaxDelay) + " ECU ticks");
  return static_cast<int>(ticks);
}

double lag_factor(double lag_s, double Ts, const char* key) {
  if (!(std::isfinite(lag_s) && lag_s >= 0.0)) bad(key, "must be a time >= 0");
  return lag_s > 0.0 ? std::exp(-Ts / lag_s) : 0.0;
}

double rate_box(double rate, double lag_s, double Ts, const char* key) {
  if (!(std::isfinite(rate) && rate >= 0.0)) bad(key, "must be a rate >= 0 (0: none)");
  return rate * (lag_s > 0.0 ? lag_s : Ts);
}

template <int N>
void condense(MpcActMatrices<N>& c, const MpcActCalibration& k, const Eigen::Matrix<int, 5, 1>& d,
              const estimation::TransformedModel& m, const MpcActTuning& t) {
  estimation::validate_model(m);
  const double Ts = k.Ts_s;
  Eigen::Matrix<double, 5, 1> c1, c2;
  for (int i = 0; i < 5; ++i) {
    const double a = k.lag_factor(i);
    // τ (1 − a) with τ = −Ts / ln a; a = 0 (no lag) gives 0.
    c1(i) = a > 0.0 ? -Ts / std::log(a) * (1.0 - a) : 0.0;
    c2(i) = Ts - c1(i);
  }
  c.B1 = m.B_t * c1.asDiagonal();
  c.B2 = m.B_t * c2.asDiagonal();
  c.G_d = Ts * m.G_t;

  const int H = k.horizon;
  std::array<int, kMpcActMaxHorizon> block_of{};
  for (int j = 0, b = 0, left = t.blocks[0]; j < H; ++j) {
    while (left == 0)
      left = t.blocks[static_cast<std::size_t>(++b)];
    block_of[static_cast<std::size_t>(j)] = b;
    --left;
  }
  // Θ: the predicted ω̃ at ticks 1..H from each decision variable alone.
  Eigen::MatrixXd Theta = Eigen::MatrixXd::Zero(N * H, kMpcActVars);
  for (int b = 0; b < kMpcActBlocks; ++b) {
    for (int i = 0; i < 5; ++i) {
      Eigen::VectorXd w = Eigen::VectorXd::Zero(N);
      Eigen::VectorXd y = Eigen::VectorXd::Zero(5);
      for (int j = 0; j < H; ++j) {
        Eigen::VectorXd in = Eigen::VectorXd::Zero(5);
        const int tick = j - d(i);
        if (tick >= 0 && block_of[static_cast<std::size_t>(tick)] == b) in(i) = 1.0;
        w += c.B1 * y + c.B2 * in;
        y = k.lag_factor.cwiseProduct(y) +
            (Eigen::VectorXd::Ones(5) - k.lag_factor).cwiseProduct(in);
        Theta.block(N * j, 5 * b + i, N, 1) = w;
      }
    }
  }
  const Eigen::VectorXd q = map_weights(N, t.q[0], t.q[1], t.q[2]);
  const Eigen::VectorXd qbar = q.replicate(H, 1);
  const Eigen::MatrixXd M = Theta.transpose() * qbar.asDiagonal();
  Eigen::MatrixXd Hq = M * Theta;
  // Moves: Σ_b ‖U_b − U_{b−1}‖²_R (U_{−1} is the last request: its part is in f).
  Eigen::MatrixXd D = Eigen::MatrixXd::Identity(kMpcActVars, kMpcActVars);
  for (int b = 1; b < kMpcActBlocks; ++b)
    D.block(5 * b, 5 * (b - 1), 5, 5) = -Eigen::MatrixXd::Identity(5, 5);
  const Eigen::VectorXd r = k.r_move.replicate(kMpcActBlocks, 1);
  Hq += D.transpose() * r.asDiagonal() * D;
  for (int b = 0; b < kMpcActBlocks; ++b)
    for (int i = 0; i < 5; ++i)
      Hq(5 * b + i, 5 * b + i) += t.effort_eps * t.blocks[static_cast<std::size_t>(b)];
  Hq = 0.5 * (Hq + Hq.transpose());
  if (Eigen::LLT<Eigen::MatrixXd>(Hq).info() != Eigen::Success)
    bad("mpc_act.r_move", "the condensed QP is not strictly convex");
  c.H = Hq;
  c.M.setZero();
  c.M.leftCols(N * H) = M;
}

}  // namespace

MpcActController::MpcActController(const MpcActTuning& t, const ActuatorModel& a,
                                   const estimation::TransformedModel& open,
                                   const estimation::TransformedModel& locked, double Ts_s) {
  if (!(std::isfinite(Ts_s) && Ts_s > 0.0)) bad("sim.ecu_period_s", "must be > 0");
  if (t.horizon < 1 || t.horizon > kMpcActMaxHorizon)
    bad("mpc_act.horizon", "must be 1.." + std::to_string(kMpcActMaxHorizon) + " ticks");
  int sum = 0;
  for (int b : t.blocks) {
    if (b < 1) bad("mpc_act.blocks", "every block must be at least 1 tick");
    sum += b;
  }
  if (sum != t.horizon)
    bad("mpc_act.blocks", "the blocks must sum to mpc_act.horizon (" + std::to_string(t.horizon) +
                              "), got " + std::to_string(sum));
  for (double r : t.r_move)
    if (!(std::isfinite(r) && r > 0.0)) bad("mpc_act.r_move", "every weight must be > 0");
  for (double q : t.q)
    if (!(std::isfinite(q) && q >= 0.0)) bad("mpc_act.q1", "weights must be >= 0");
  if (!(std::isfinite(t.effort_eps) && t.effort_eps >= 0.0))
    bad("mpc_act.effort_eps", "must be >= 0");
  cal_.Ts_s = Ts_s;
  cal_.horizon = t.horizon;
  cal_.engine_delay_ticks = delay_ticks(a.engine_dead_time_s, Ts_s, "truck.engine_dead_time_s");
  cal_.brake_delay_ticks = delay_ticks(a.brake_dead_time_s, Ts_s, "truck.brake_dead_time_s");
  cal_.lag_factor(0) = lag_factor(a.engine_lag_s, Ts_s, "truck.engine_lag_s");
  cal_.rate_box_Nm(0) =
      rate_box(a.engine_rate_limit_Nm_per_s, a.engine_lag_s, Ts_s, "truck.engine_rate_limit");
  for (int i = 1; i < 5; ++i) {
    cal_.lag_factor(i) = lag_factor(a.brake_lag_s, Ts_s, "truck.brake_lag_s");
    cal_.rate_box_Nm(i) = rate_box(a.brake_rate_limit_Nm_per_s, a.brake_lag_s, Ts_s,
                                   "truck.brake_rate_limit_Nm_per_s");
  }
  for (int i = 0; i < 5; ++i)
    cal_.r_move(i) = t.r_move[static_cast<std::size_t>(i)];
  Eigen::Matrix<int, 5, 1> d;
  d(0) = cal_.engine_delay_ticks;
  for (int i = 1; i < 5; ++i)
    d(i) = cal_.brake_delay_ticks;
  condense<4>(cal_.open, cal_, d, open, t);
  condense<3>(cal_.locked, cal_, d, locked, t);
  setup();
}

}  // namespace difflock::control
