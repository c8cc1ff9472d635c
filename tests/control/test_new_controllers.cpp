// Issue 16's controllers (mpc_act, smc_exp, alloc) and the factored box QP, against their
// definitions: closed forms, another solver, the controllers' own models, and properties
// (requests within limits, allocation-free ticks, calibration round trips).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "difflock/common/error.hpp"
#include "difflock/control/alloc.hpp"
#include "difflock/control/calibration_json.hpp"
#include "difflock/control/controller.hpp"
#include "difflock/control/ecu.hpp"
#include "difflock/control/mpc_act.hpp"
#include "difflock/control/smc.hpp"
#include "difflock/control/smc_exp.hpp"
#include "difflock/estimation/model.hpp"
#include "difflock/linalg/box_qp.hpp"
#include "difflock/linalg/factored_box_qp.hpp"
#include "difflock/test/alloc_counter.hpp"

using namespace difflock::control;
using difflock::estimation::derived_six_by_four_model;
using difflock::estimation::TransformedModel;
using difflock::estimation::VehicleParams;
namespace linalg = difflock::linalg;

namespace {

constexpr double kTs = 0.01;

struct Models {
  VehicleParams p;
  TransformedModel open = derived_six_by_four_model(p, false);
  TransformedModel locked = derived_six_by_four_model(p, true);
};

template <int N>
ControlProblem<N> random_problem(std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  ControlProblem<N> p;
  for (int i = 0; i < N; ++i) {
    p.omega(i) = i == 0 ? 25.0 + 5.0 * uni(rng) : 15.0 * uni(rng);
    p.ref(i) = i == 0 ? p.omega(0) + 3.0 * uni(rng) : 0.85 * (uni(rng) < 0 ? -1.0 : 1.0);
    p.force(i) = i == 0 ? 8000.0 + 6000.0 * uni(rng) : 10000.0 * uni(rng);
  }
  p.ref_avg_rate = 0.5 * uni(rng);
  p.u_min.setZero();
  p.u_max << 2400.0 * (0.5 + 0.5 * uni(rng)), Vec5::Constant(20000.0).tail<4>();
  if (uni(rng) > 0.6) p.u_min(0) = p.u_max(0) = 800.0;  // driver_hold-like fixed engine
  p.u_applied << 1500.0 * (1.0 + uni(rng)), Vec5::Zero().tail<4>();
  return p;
}

template <int N>
bool within(const ControlProblem<N>& p, const Vec5& u) {
  return u.allFinite() && (u.array() >= p.u_min.array()).all() &&
         (u.array() <= p.u_max.array()).all();
}

template <int N>
Eigen::Matrix<double, N, N> random_spd(std::mt19937& rng, double cond) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, N, N> A;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      A(i, j) = g(rng);
  Eigen::Matrix<double, N, N> H = A * A.transpose() / N;
  H.diagonal().array() += 1.0 / cond;
  return H;
}

}  // namespace

// ---- factored box QP --------------------------------------------------------------------

// Same minimizer as the reference solver (box_qp.hpp, itself checked against enumeration of
// all 3^N active sets) on random strictly convex problems, warm sequences included, with
// the factor only modified (never recomputed) after the first solve.
TEST(FactoredBoxQp, MatchesTheReferenceSolverWarmAndCold) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Matrix<double, 8, 8> H = random_spd<8>(rng, 1e4);
    linalg::FactoredBoxQp<8> qp;
    ASSERT_TRUE(qp.set_hessian(H));
    for (int tick = 0; tick < 25; ++tick) {
      Eigen::Matrix<double, 8, 1> f, lo, up;
      for (int i = 0; i < 8; ++i) {
        f(i) = 3.0 * uni(rng);
        lo(i) = -0.5 - std::abs(uni(rng));
        up(i) = 0.5 + std::abs(uni(rng));
      }
      if (tick % 7 == 3) lo(2) = up(2) = 0.25;  // a fixed variable
      const auto ref = linalg::solve_box_qp<8>(H, f, lo, up);
      const auto& res = qp.solve(f, lo, up);
      ASSERT_EQ(ref.status, linalg::BoxQpStatus::optimal);
      ASSERT_EQ(res.status, linalg::BoxQpStatus::optimal) << trial << "/" << tick;
      EXPECT_LE((res.x - ref.x).cwiseAbs().maxCoeff(), 1e-9) << trial << "/" << tick;
      EXPECT_LE(res.kkt_residual, 1e-10);
    }
    EXPECT_EQ(qp.stats().full_factorizations, 2);  // set_hessian's check + the first solve
    EXPECT_GT(qp.stats().deletions + qp.stats().appends, 0);
  }
}

// At horizon size (N = 15): every answer satisfies the KKT conditions (natural residual, the
// unique minimizer of a strictly convex QP) and lies in the box; an unchanged problem is
// one free-block solve with no factorization work.
TEST(FactoredBoxQp, HorizonSizeIsOptimalAndReusesTheFactor) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const Eigen::Matrix<double, 15, 15> H = random_spd<15>(rng, 1e6);
  linalg::FactoredBoxQp<15> qp;
  ASSERT_TRUE(qp.set_hessian(H));
  Eigen::Matrix<double, 15, 1> f, lo, up;
  for (int tick = 0; tick < 300; ++tick) {
    for (int i = 0; i < 15; ++i) {
      f(i) = std::sin(0.05 * tick + i) + 0.3 * uni(rng);
      lo(i) = -0.4;
      up(i) = 0.4 + 0.1 * (i % 3);
    }
    const auto& res = qp.solve(f, lo, up);
    ASSERT_EQ(res.status, linalg::BoxQpStatus::optimal) << tick;
    const double scale = 1.0 + f.cwiseAbs().maxCoeff();
    EXPECT_LE(res.kkt_residual, 1e-11 * scale) << tick;
    EXPECT_TRUE((res.x.array() >= lo.array()).all() && (res.x.array() <= up.array()).all());
  }
  const auto before = qp.stats();
  const auto& again = qp.solve(f, lo, up);
  EXPECT_EQ(again.iterations, 1);
  EXPECT_EQ(qp.stats().deletions, before.deletions);
  EXPECT_EQ(qp.stats().appends, before.appends);
  EXPECT_EQ(qp.stats().full_factorizations, before.full_factorizations);
}

TEST(FactoredBoxQp, NotConvexAndBadInputAreStatuses) {
  Eigen::Matrix<double, 3, 3> H = Eigen::Matrix<double, 3, 3>::Identity();
  H(2, 2) = -1.0;
  linalg::FactoredBoxQp<3> qp;
  EXPECT_FALSE(qp.set_hessian(H));
  const Eigen::Vector3d f(1.0, 2.0, 3.0), lo(-1.0, 0.5, -1.0), up(1.0, 1.0, 1.0);
  EXPECT_EQ(qp.solve(f, lo, up).status, linalg::BoxQpStatus::not_convex);
  EXPECT_EQ(qp.result().x(1), 0.5);  // clamp(0) into the box
  ASSERT_TRUE(qp.set_hessian(Eigen::Matrix<double, 3, 3>::Identity()));
  EXPECT_EQ(qp.solve(Eigen::Vector3d(std::nan(""), 0, 0), lo, up).status,
            linalg::BoxQpStatus::bad_input);
  EXPECT_EQ(qp.solve(f, up, lo).status, linalg::BoxQpStatus::bad_input);
}

// ---- smc_exp -------------------------------------------------------------------------------

// δ0 = 1 and λ = 0 is the thesis's SMC: the same request on random problems.
TEST(SmcExp, WithConstantGainIsTheThesisSmc) {
  const Models m;
  SmcExpTuning te;
  te.delta0 = 1.0;
  te.lambda_per_s = 0.0;
  SmcTuning ts;
  SmcExpController exp_c(te, m.open, m.locked);
  SmcController smc(ts, m.open, m.locked);
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const auto p4 = random_problem<4>(rng);
    Vec5 a, b;
    exp_c.step(p4, a);
    smc.step(p4, b);
    EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + b.cwiseAbs().maxCoeff()));
    const auto p3 = random_problem<3>(rng);
    exp_c.step(p3, a);
    smc.step(p3, b);
    EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + b.cwiseAbs().maxCoeff()));
  }
}

// The gain is Fallaha's k / N(s), N = δ0 + (1 − δ0) exp(−α |s|^p): k at the surface, k/δ0
// far from it; unconstrained, the surface follows the whole law ṡ = −(k/N) sat(s/φ) − λ s.
TEST(SmcExp, FollowsTheExponentialReachingLawWhenUnconstrained) {
  const Models m;
  SmcExpTuning t;
  t.lambda_per_s = 3.0;
  SmcExpController c(t, m.open, m.locked);
  EXPECT_DOUBLE_EQ(c.reaching_gain(10.0, 0.0), 10.0);
  EXPECT_NEAR(c.reaching_gain(10.0, 1e3), 10.0 / t.delta0, 1e-9);
  const double s = 1.7;
  EXPECT_NEAR(c.reaching_gain(10.0, s),
              10.0 / (t.delta0 + (1.0 - t.delta0) * std::exp(-t.alpha_per_radps * s)), 1e-12);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    auto p = random_problem<4>(rng);
    p.u_min = Vec5::Constant(-1e7);
    p.u_max = Vec5::Constant(1e7);
    Vec5 u;
    ASSERT_EQ(c.step(p, u).status, ControllerStatus::ok);
    // ε‖u‖² (1e-9) moves the minimizer off the exact law by about ε‖u‖ / (b² q): < 1e-3.
    const Eigen::Vector4d sdot =
        m.open.B_t * u + m.open.G_t * p.force - Eigen::Vector4d(p.ref_avg_rate, 0.0, 0.0, 0.0);
    const Eigen::Vector4d k = map_weights(4, t.k[0], t.k[1], t.k[2]);
    for (int i = 0; i < 4; ++i) {
      const double si = p.omega(i) - p.ref(i);
      const double want = -c.reaching_gain(k(i), si) * std::clamp(si / t.phi_radps, -1.0, 1.0) -
                          t.lambda_per_s * si;
      EXPECT_NEAR(sdot(i), want, 1e-3 * (1.0 + std::abs(want))) << trial << " " << i;
    }
  }
}

// ---- alloc -----------------------------------------------------------------------------------

// Unsaturated, the allocation is the W-weighted minimum-norm solution of B̃ u = v, v the
// desired rate of the proportional law minus the estimated tire forces (closed form
// W⁻¹B̃ᵀ(B̃W⁻¹B̃ᵀ)⁻¹v with B̃ of full row rank).
TEST(Alloc, UnsaturatedIsTheWeightedMinimumNormSolution) {
  const Models m;
  AllocTuning t;
  t.w_engine = 0.5;
  t.w_brake = 2.0;
  AllocController c(t, m.open, m.locked);
  std::mt19937 rng(9);
  Eigen::Matrix<double, 5, 1> winv;
  winv << 1.0 / t.w_engine, Vec5::Constant(1.0 / t.w_brake).tail<4>();
  for (int trial = 0; trial < 50; ++trial) {
    auto p = random_problem<4>(rng);
    p.u_min = Vec5::Constant(-1e9);
    p.u_max = Vec5::Constant(1e9);
    Vec5 u;
    ASSERT_EQ(c.step(p, u).status, ControllerStatus::ok);
    const Eigen::Vector4d lam =
        map_weights(4, t.bandwidth_radps[0], t.bandwidth_radps[1], t.bandwidth_radps[2]);
    Eigen::Vector4d v = -(lam.cwiseProduct(p.omega - p.ref)) - m.open.G_t * p.force;
    v(0) += p.ref_avg_rate;
    const Eigen::MatrixXd B = m.open.B_t;
    const Eigen::MatrixXd BW = B * winv.asDiagonal();
    const Vec5 want = winv.asDiagonal() * B.transpose() * (BW * B.transpose()).llt().solve(v);
    EXPECT_LE((u - want).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + want.cwiseAbs().maxCoeff()));
    EXPECT_LE((B * u - v).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + v.cwiseAbs().maxCoeff()));
  }
}

// Where the free inputs cannot reach v (here the engine and brakes 2 and 4 held, brakes 1
// and 3 free: two inputs for four rates), the allocation is the Q-weighted least-squares
// solution (B_Fᵀ Q B_F)⁻¹ B_Fᵀ Q (v − B_held u_held), Q = diag(map(alloc.q)): the thesis's
// priority (Table 4.3, q = [1, 10³, 1]) puts the primary difference before the average,
// so its residual is no larger than with equal weights.
TEST(Alloc, SaturatedIsTheQWeightedLeastSquaresSolution) {
  const Models m;
  AllocTuning equal;
  equal.q = {1.0, 1.0, 1.0};
  const AllocTuning thesis;  // q = [1, 1e3, 1]
  AllocController c(thesis, m.open, m.locked), c_equal(equal, m.open, m.locked);
  std::mt19937 rng(11);
  const Eigen::Vector4d q = map_weights(4, thesis.q[0], thesis.q[1], thesis.q[2]);
  const Eigen::MatrixXd B = m.open.B_t;
  int primary_better = 0;
  for (int trial = 0; trial < 50; ++trial) {
    auto p = random_problem<4>(rng);
    p.u_min = Vec5::Constant(-1e9);
    p.u_max = Vec5::Constant(1e9);
    for (int held : {0, 2, 4})
      p.u_min(held) = p.u_max(held) = 100.0 * held;
    Vec5 u, u_equal;
    ASSERT_EQ(c.step(p, u).status, ControllerStatus::ok);
    ASSERT_EQ(c_equal.step(p, u_equal).status, ControllerStatus::ok);
    const Eigen::Vector4d lam = map_weights(4, thesis.bandwidth_radps[0], thesis.bandwidth_radps[1],
                                            thesis.bandwidth_radps[2]);
    Eigen::Vector4d v = -(lam.cwiseProduct(p.omega - p.ref)) - m.open.G_t * p.force;
    v(0) += p.ref_avg_rate;
    Eigen::Matrix<double, 4, 2> Bf;
    Bf << B.col(1), B.col(3);
    const Eigen::Vector4d rest =
        v - B.col(0) * p.u_min(0) - B.col(2) * p.u_min(2) - B.col(4) * p.u_min(4);
    const Eigen::Vector2d want =
        (Bf.transpose() * q.asDiagonal() * Bf).ldlt().solve(Bf.transpose() * q.asDiagonal() * rest);
    EXPECT_NEAR(u(1), want(0), 1e-6 * (1.0 + want.cwiseAbs().maxCoeff())) << trial;
    EXPECT_NEAR(u(3), want(1), 1e-6 * (1.0 + want.cwiseAbs().maxCoeff())) << trial;
    const double r = std::abs((B * u - v)(1)), r_equal = std::abs((B * u_equal - v)(1));
    EXPECT_LE(r, r_equal * (1.0 + 1e-9) + 1e-9) << trial;
    primary_better += r < 0.5 * r_equal ? 1 : 0;
  }
  EXPECT_GT(primary_better, 0) << "the priority must matter somewhere";
}

// ---- every new controller: limits, bad input --------------------------------------------------

TEST(NewControllers, EveryRequestFiniteAndWithinLimits) {
  const Models m;
  MpcActController mpc(MpcActTuning{}, ActuatorModel{}, m.open, m.locked, kTs);
  SmcExpController smc(SmcExpTuning{}, m.open, m.locked);
  AllocController alloc(AllocTuning{}, m.open, m.locked);
  SyncController* all[] = {&mpc, &smc, &alloc};
  std::mt19937 rng(13);
  for (SyncController* c : all) {
    for (int i = 0; i < 300; ++i) {
      Vec5 u;
      const auto p4 = random_problem<4>(rng);
      const StepInfo s4 = c->step(p4, u);
      EXPECT_TRUE(within(p4, u)) << to_string(c->kind());
      EXPECT_EQ(s4.status, ControllerStatus::ok) << to_string(c->kind());
      const auto p3 = random_problem<3>(rng);
      c->step(p3, u);
      EXPECT_TRUE(within(p3, u)) << to_string(c->kind());
    }
    ControlProblem<4> bad = random_problem<4>(rng);
    bad.omega(1) = std::nan("");
    Vec5 u;
    EXPECT_EQ(c->step(bad, u).status, ControllerStatus::bad_input);
    EXPECT_TRUE(u.allFinite());
  }
}

// ---- mpc_act -----------------------------------------------------------------------------

// The controller's own model as the plant (delay chain, lags, held tire forces): from a
// spun-out state every difference settles at its reference and the average follows its
// reference, with slow brakes (30 ms + 60 ms) and within the rate limit, which the first
// move's box keeps inactive on the model (so the prediction is exact).
TEST(MpcAct, SettlesOnItsOwnModelWithSlowBrakesInsideTheRateLimit) {
  const Models m;
  ActuatorModel a;
  a.brake_dead_time_s = 0.03;
  a.brake_lag_s = 0.06;
  MpcActController c(MpcActTuning{}, a, m.open, m.locked, kTs);
  const int d_b = 3, d_e = 2;
  const double ab = std::exp(-kTs / a.brake_lag_s), ae = std::exp(-kTs / a.engine_lag_s);
  ControlProblem<4> p;
  p.omega << 30.0, 6.0, 2.0, -1.0;
  p.ref << 28.0, 0.85, 0.85, -0.85;
  // Forces the actuators can hold: the engine balances the average at 1200 N m (of 2400).
  p.force << -m.open.B_t(0, 0) * 1200.0 / m.open.G_t(0, 0), -3000.0, 1500.0, 800.0;
  p.u_min.setZero();
  p.u_max << 2400.0, Vec5::Constant(20000.0).tail<4>();
  // Plant: actuator lag states y, delay lines (newest first).
  Vec5 y = Vec5::Zero();
  y(0) = 1500.0;
  std::vector<Vec5> line(20, y);
  double worst_rate = 0.0;
  for (int k = 0; k < 300; ++k) {
    p.u_applied = y;
    Vec5 u;
    ASSERT_NE(c.step(p, u).status, ControllerStatus::qp_failed);
    ASSERT_TRUE(within(p, u));
    line.insert(line.begin(), u);
    line.pop_back();
    Vec5 in;
    in(0) = line[static_cast<std::size_t>(d_e)](0);
    for (int i = 1; i < 5; ++i)
      in(i) = line[static_cast<std::size_t>(d_b)](i);
    // Exact ZOH of ẏ = (in − y)/τ and ω̃˙ = B̃ y + G̃ F̃ over one tick.
    Vec5 integral;
    for (int i = 0; i < 5; ++i) {
      const double aa = i == 0 ? ae : ab, tau = i == 0 ? a.engine_lag_s : a.brake_lag_s;
      integral(i) = kTs * in(i) + tau * (1.0 - aa) * (y(i) - in(i));
      if (i > 0) worst_rate = std::max(worst_rate, std::abs(in(i)-y(i)) / tau);
      y(i) = aa * y(i) + (1.0 - aa) * in(i);
    }
    p.omega += m.open.B_t * integral + kTs * m.open.G_t * p.force;
  }
  for (int i = 1; i < 4; ++i)
    EXPECT_NEAR(p.omega(i), p.ref(i), 0.02) << i;
  EXPECT_LE(worst_rate, a.brake_rate_limit_Nm_per_s * (1.0 + 1e-9));
}

TEST(MpcAct, DesignRejectsBadBlocksNamingTheKey) {
  const Models m;
  MpcActTuning t;
  t.blocks = {1, 3, 10};
  try {
    MpcActController c(t, ActuatorModel{}, m.open, m.locked, kTs);
    FAIL() << "accepted blocks that do not sum to the horizon";
  } catch (const difflock::InputError& e) {
    EXPECT_EQ(e.where().key, "mpc_act.blocks");
  }
  ActuatorModel slow;
  slow.brake_dead_time_s = 0.5;
  try {
    MpcActController c(MpcActTuning{}, slow, m.open, m.locked, kTs);
    FAIL() << "accepted a dead time beyond the delay chain";
  } catch (const difflock::InputError& e) {
    EXPECT_EQ(e.where().key, "truck.brake_dead_time_s");
  }
}

// ---- through the ECU: calibration round trip, allocation-free tick -------------------------

namespace {

EcuDesign design_for(ControllerKind k) {
  EcuDesign d;
  d.config.controller = k;
  d.config.monitor.enabled = false;
  return d;
}

EcuInput spin_input(double t, double spin = 8.0) {
  EcuInput in;
  in.t_s = t;
  in.wheel_speed_radps = {22.0 + spin, 22.0, 22.0, 22.0};
  in.speed_mps = 10.5;
  in.grade_rad = 0.0;
  in.driver_engine_request_Nm = 1500.0;
  in.engine_torque_Nm = 1500.0;
  in.engine_max_torque_Nm = 2400.0;
  return in;
}

}  // namespace

TEST(NewControllers, CalibrationRoundTripsAndDrivesTheSameEcu) {
  for (ControllerKind k :
       {ControllerKind::mpc_act, ControllerKind::smc_exp, ControllerKind::alloc}) {
    const Calibration cal = calibrate(design_for(k));
    const std::string text = calibration_to_json(cal);
    const Calibration back = calibration_from_json(text, "test");
    EXPECT_EQ(calibration_to_json(back), text) << to_string(k);
    Ecu a(cal), b(back);
    EcuOutput oa, ob;
    for (int i = 0; i < 50; ++i) {
      a.tick(spin_input(0.01 * i), oa);
      b.tick(spin_input(0.01 * i), ob);
      EXPECT_EQ(oa.engine_request_Nm, ob.engine_request_Nm) << to_string(k);
      EXPECT_EQ(oa.brake_request_Nm, ob.brake_request_Nm) << to_string(k);
    }
    EXPECT_TRUE(oa.engine_override) << to_string(k);
  }
}

TEST(NewControllers, EcuTickIsAllocationFree) {
  for (ControllerKind k :
       {ControllerKind::mpc_act, ControllerKind::smc_exp, ControllerKind::alloc}) {
    Ecu ecu(design_for(k));
    EcuOutput out;
    ASSERT_TRUE(difflock::test::allocation_counting_active());
    difflock::test::AllocationCounter counter;
    for (int i = 0; i < 200; ++i)
      ecu.tick(spin_input(0.01 * i, 8.0 - 0.03 * i), out);
    for (int i = 200; i < 400; ++i) {
      EcuInput in = spin_input(0.01 * i, 0.0);
      in.lock_engaged = {true, false, false};
      in.wheel_speed_radps = {23.0 + 0.01 * (i - 200), 21.0, 23.0, 21.0 + 0.01 * (i - 200)};
      ecu.tick(in, out);
    }
    ecu.reset();
    ecu.tick(spin_input(5.0), out);
    EXPECT_EQ(counter.count(), 0) << to_string(k);
    EXPECT_EQ(out.phase, Phase::sync_ia) << to_string(k);
  }
}

// mpc_act's own QPs (the 15-variable horizon problems of a synchronization, both
// configurations): each tick's answer — from the factor the controller carries and updates
// across ticks — equals a cold solve that factors from scratch at every working-set change,
// and satisfies the KKT conditions (the natural residual relative to the gradient's scale).
TEST(MpcAct, QpAnswersEqualARefactoringSolveAndAreOptimal) {
  Ecu ecu(design_for(ControllerKind::mpc_act));
  EcuOutput out;
  const auto* c = static_cast<const MpcActController*>(ecu.controller());
  ASSERT_NE(c, nullptr);
  long long updates = 0;
  int solved = 0, with_active_bounds = 0;
  for (int i = 0; i < 400; ++i) {
    EcuInput in = spin_input(0.01 * i, 8.0 - 0.03 * (i % 200));
    if (i >= 200) {
      in.lock_engaged = {true, false, false};
      in.wheel_speed_radps = {23.0 + 0.01 * (i - 200), 21.0, 23.0, 21.0 + 0.01 * (i - 200)};
    }
    ecu.tick(in, out);
    const MpcActController::Qp* qp = c->last_qp();
    if (qp == nullptr) continue;
    ++solved;
    const auto& r = qp->result();
    ASSERT_EQ(r.status, linalg::BoxQpStatus::optimal) << i;
    updates += r.work.factor_updates;
    linalg::FactoredBoxQp<kMpcActVars> ref(
        linalg::FactoredBoxQpOptions{.policy = linalg::FactorPolicy::refactor});
    ASSERT_TRUE(ref.set_hessian(qp->hessian()));
    const auto& rr = ref.solve(qp->last_f(), qp->last_lower(), qp->last_upper());
    ASSERT_EQ(rr.status, linalg::BoxQpStatus::optimal) << i;
    const double scale =
        qp->hessian().cwiseAbs().maxCoeff() * std::max(1.0, r.x.cwiseAbs().maxCoeff()) +
        qp->last_f().cwiseAbs().maxCoeff();
    EXPECT_LE(r.kkt_residual, 1e-9 * scale) << i;
    // Requests in N m: agreement to 1 mN m.
    EXPECT_LE((r.x - rr.x).cwiseAbs().maxCoeff(), 1e-3) << i;
    bool active = false;
    for (int k = 0; k < kMpcActVars; ++k)
      active = active || r.x(k) == qp->last_lower()(k) || r.x(k) == qp->last_upper()(k);
    with_active_bounds += active;
  }
  EXPECT_GT(solved, 300);
  EXPECT_GT(with_active_bounds, 0);  // the constrained case is covered
  EXPECT_GT(updates, 0);             // and the updated factor is what answered
}
