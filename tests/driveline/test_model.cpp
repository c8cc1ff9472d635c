// Derived driveline model against the thesis closed forms (2.11), (2.12), (2.15), (2.16)
// and against physics (power balance, torque split, lock kinematics) for every layout.
//
// Checked by hand before trusting them (massless intermediate shafts, ideal differentials):
// (2.11c-g) and (2.12b-g) are correct as printed; (2.15b)/(2.16b) omit the factor r that
// (2.11g) carries, so the tests compare T G with r times (2.15b)/(2.16b).

#include <gtest/gtest.h>

#include <random>

#include "difflock/driveline/model.hpp"

namespace dl = difflock::driveline;

namespace {

struct Case {
  double J_e, J_w, r, n_ia, n_iw;
};

std::vector<Case> random_cases() {
  std::mt19937 rng(20260101);
  std::uniform_real_distribution<double> log_u(-1.0, 1.0);
  std::vector<Case> out{{22.49728, 50.0, 0.5, 1.0, 3.42}};
  for (int i = 0; i < 8; ++i) {
    out.push_back({5.0 * std::pow(10.0, log_u(rng)), 50.0 * std::pow(10.0, log_u(rng)),
                   0.5 * std::pow(10.0, 0.5 * log_u(rng)), std::pow(10.0, 0.3 * log_u(rng)),
                   3.0 * std::pow(10.0, 0.5 * log_u(rng))});
  }
  return out;
}

dl::Topology six_by_four(double n_ia, double n_iw) {
  auto spec = [](std::string name, double ratio, std::string a, std::string b) {
    dl::DifferentialSpec s;
    s.name = std::move(name);
    s.ratio = ratio;
    s.out = {std::move(a), std::move(b)};
    return s;
  };
  return dl::Topology(
      "6x4", "ia",
      {spec("ia", n_ia, "iw_front", "iw_rear"), spec("iw_front", n_iw, "wheel1", "wheel2"),
       spec("iw_rear", n_iw, "wheel3", "wheel4")});
}

/// max |a - b| / max |b|: the "relative" of the acceptance criterion, per matrix.
double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1.0;
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

constexpr double kTol = 1e-12;

std::vector<dl::LockSet> all_lock_sets(const dl::Topology& t) {
  std::vector<dl::LockSet> out;
  for (unsigned m = 0; m < (1u << t.n_differentials()); ++m) {
    dl::LockSet s;
    for (int d = 0; d < t.n_differentials(); ++d)
      s.set(d, ((m >> d) & 1u) != 0);
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(Model, SixByFourOpenMatchesEq2_11) {
  for (const Case& c : random_cases()) {
    const auto topo = six_by_four(c.n_ia, c.n_iw);
    const auto m = dl::derive_model(topo, {}, {c.J_e, c.J_w, c.r});
    const double je = c.J_e * c.n_ia * c.n_ia * c.n_iw * c.n_iw;
    const double den = je + 4 * c.J_w;
    const double alpha = c.n_ia * c.n_iw / den;                       // (2.11c)
    const double beta = je / (4 * c.J_w * den);                       // (2.11d)
    const double gamma = -(3 * je + 16 * c.J_w) / (4 * c.J_w * den);  // (2.11e)
    Eigen::MatrixXd b(4, 5), g(4, 4);
    b << alpha, gamma, beta, beta, beta,  // (2.11f)
        alpha, beta, gamma, beta, beta,   //
        alpha, beta, beta, gamma, beta,   //
        alpha, beta, beta, beta, gamma;
    g = b.rightCols(4) * c.r;  // (2.11g)
    EXPECT_LT(rel_err(m.B, b), kTol) << c.J_e << " " << c.J_w;
    EXPECT_LT(rel_err(m.G, g), kTol);
  }
}

TEST(Model, SixByFourIaLockedMatchesEq2_12) {
  for (const Case& c : random_cases()) {
    const auto topo = six_by_four(c.n_ia, c.n_iw);
    const auto m = dl::derive_model(topo, dl::parse_locks(topo, "ia"), {c.J_e, c.J_w, c.r});
    const double je = c.J_e * c.n_ia * c.n_ia * c.n_iw * c.n_iw;
    const double den = je + 4 * c.J_w;
    const double alpha = c.n_ia * c.n_iw / den;                  // (2.12b)
    const double beta = (je + 2 * c.J_w) / (2 * c.J_w * den);    // (2.12c)
    const double gamma = -(je + 6 * c.J_w) / (2 * c.J_w * den);  // (2.12d)
    const double delta = -1.0 / den;                             // (2.12e)
    Eigen::MatrixXd b(4, 5);
    b << alpha, gamma, beta, delta, delta,  // (2.12f)
        alpha, beta, gamma, delta, delta,   //
        alpha, delta, delta, gamma, beta,   //
        alpha, delta, delta, beta, gamma;
    EXPECT_LT(rel_err(m.B, b), kTol);
    EXPECT_LT(rel_err(m.G, b.rightCols(4) * c.r), kTol);  // (2.12g)
  }
}

TEST(Model, SixByFourTransformedMatchesEq2_13To2_16) {
  Eigen::MatrixXd t(4, 4);  // (2.13)
  t << 0.25, 0.25, 0.25, 0.25, 0.5, 0.5, -0.5, -0.5, 1, -1, 0, 0, 0, 0, 1, -1;
  for (const Case& c : random_cases()) {
    const auto topo = six_by_four(c.n_ia, c.n_iw);
    const double je = c.J_e * c.n_ia * c.n_ia * c.n_iw * c.n_iw;
    const double a = 1.0 / (je + 4 * c.J_w);
    const double h = 1.0 / (2 * c.J_w);
    const double w = 1.0 / c.J_w;
    Eigen::MatrixXd bt(4, 5), gt(4, 4);         // (2.15a), (2.15b)
    bt << c.n_ia * c.n_iw * a, -a, -a, -a, -a,  //
        0, -h, -h, h, h,                        //
        0, -w, w, 0, 0,                         //
        0, 0, 0, -w, w;
    gt = bt.rightCols(4);
    gt.col(0)(0) = -a;

    const auto open = dl::derive_model(topo, {}, {c.J_e, c.J_w, c.r});
    EXPECT_EQ(open.state_names, (std::vector<std::string>{"avg", "ia", "iw_front", "iw_rear"}));
    EXPECT_LT(rel_err(open.T, t), kTol);
    EXPECT_LT(rel_err(open.T_inv, t.inverse()), kTol);
    EXPECT_LT(rel_err(open.B_tilde, bt), kTol);
    // (2.15b) as printed lacks r: the physics (and (2.11g)) give r times it.
    EXPECT_LT(rel_err(open.G_tilde, c.r * gt), kTol);
    Eigen::Vector4d diag(-4 * c.r * a, -c.r * w, -c.r * w, -c.r * w);
    EXPECT_LT(rel_err(open.G_tilde_forces, Eigen::MatrixXd(diag.asDiagonal())), kTol);
    // (3.26): the wheel-speed columns of the thesis's measurement matrix.
    Eigen::MatrixXd c326(4, 4);
    c326 << 1, 0.5, 0.5, 0, 1, 0.5, -0.5, 0, 1, -0.5, 0, 0.5, 1, -0.5, 0, -0.5;
    EXPECT_LT(rel_err(open.T_inv, c326), kTol);

    // IA locked: (2.16a) = (2.15a) without the second row; state [avg, iw_front, iw_rear].
    const auto locked = dl::derive_model(topo, dl::parse_locks(topo, "ia"), {c.J_e, c.J_w, c.r});
    const std::vector<int> rows{0, 2, 3};
    EXPECT_EQ(locked.state_names, (std::vector<std::string>{"avg", "iw_front", "iw_rear"}));
    EXPECT_LT(rel_err(locked.T, t(rows, Eigen::all)), kTol);
    EXPECT_LT(rel_err(locked.B_tilde, bt(rows, Eigen::all)), kTol);
    EXPECT_LT(rel_err(locked.G_tilde, c.r * gt(rows, Eigen::all)), kTol);  // r * (2.16b)
    // On the reduced space T_inv is the right inverse of T (T T_inv = I); T_inv T is the
    // identity only on wheel speeds the lock allows (omega_1 + omega_2 = omega_3 + omega_4)
    // and otherwise projects out the front-rear difference.
    EXPECT_TRUE((locked.T * locked.T_inv).isIdentity(kTol));
    Eigen::Vector4d allowed(3.0, 5.0, 6.0, 2.0), forbidden(1.0, 1.0, -1.0, -1.0);
    EXPECT_LT((locked.T_inv * locked.T * allowed - allowed).norm(), kTol * allowed.norm());
    EXPECT_LT((locked.T_inv * locked.T * forbidden).norm(), kTol);
    // (3.26) with omega_12-34 = 0: columns avg, iw_front, iw_rear.
    const std::vector<int> cols{0, 2, 3};
    EXPECT_LT(rel_err(locked.T_inv, c326(Eigen::all, cols)), kTol);
    // The force map is diagonal in transformed forces, and T G = G_tilde_forces T exactly:
    // the IA force component F_12-34 moves no state (it is absorbed by the lock).
    Eigen::Vector3d ldiag(-4 * c.r * a, -c.r * w, -c.r * w);
    EXPECT_LT(rel_err(locked.G_tilde_forces, Eigen::MatrixXd(ldiag.asDiagonal())), kTol);
    EXPECT_LT(rel_err(locked.G_tilde_forces * locked.T, locked.G_tilde), kTol);
  }
}

// Physics for every layout and lock combination: power balance, equal torque split at open
// differentials, equal output speeds (and accelerations) at locked ones.
TEST(Model, PowerBalanceTorqueSplitAndLocksEveryLayout) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> pos(0.2, 2.0);
  int checked = 0;
  for (const auto& name : dl::builtin_layout_names()) {
    const auto topo = dl::builtin_layout(name);
    const int n = topo.n_wheels();
    const Eigen::MatrixXd shaft_map = dl::shafts_from_wheels(topo);
    for (const auto& locks : all_lock_sets(topo)) {
      for (int trial = 0; trial < 3; ++trial) {
        const dl::ModelParams p{20.0 * pos(rng), 50.0 * pos(rng), 0.5 * pos(rng)};
        const auto m = dl::derive_model(topo, locks, p);
        const Eigen::MatrixXd s = dl::constraint_null_basis(topo, locks);
        Eigen::VectorXd z(s.cols());
        for (Eigen::Index i = 0; i < z.size(); ++i)
          z(i) = 30.0 * u(rng);
        const Eigen::VectorXd shafts = s * z;
        Eigen::VectorXd wheels(n);
        for (int w = 0; w < n; ++w)
          wheels(w) = shafts(topo.wheel_shaft(w));
        Eigen::VectorXd in(n + 1), f(n);
        for (int i = 0; i <= n; ++i)
          in(i) = 5000.0 * u(rng);
        for (int i = 0; i < n; ++i)
          f(i) = 10000.0 * u(rng);
        const Eigen::VectorXd acc = m.B * in + m.G * f;
        const Eigen::VectorXd shaft_acc = shaft_map * acc;
        const double w_e = shafts(0);
        const double a_e = shaft_acc(0);
        EXPECT_NEAR(m.engine_from_wheels.dot(wheels), w_e, 1e-12 * shafts.norm());

        // dE/dt of engine (at its constrained speed) plus wheels = external power.
        const double de = p.J_e * w_e * a_e + p.J_w * wheels.dot(acc);
        double power = in(0) * w_e;
        double scale = std::abs(in(0) * w_e);
        for (int w = 0; w < n; ++w) {
          const double pw = -(in(1 + w) + p.r * f(w)) * wheels(w);
          power += pw;
          scale += std::abs(in(1 + w) * wheels(w)) + std::abs(p.r * f(w) * wheels(w));
        }
        EXPECT_LT(std::abs(de - power), 1e-12 * scale)
            << name << " " << dl::format_locks(topo, locks);

        // Accelerations satisfy the constraints (locked outputs keep equal speed).
        EXPECT_LT((dl::constraint_matrix(topo, locks) * shaft_acc).norm(),
                  1e-12 * shaft_acc.norm());
        // Torques: into wheel w from the driveline T_w = J_w a_w + T_bw + r F_w; into a
        // massless differential input (T_a + T_b) / N; at the root T_e - J_e a_e.
        Eigen::VectorXd shaft_torque = Eigen::VectorXd::Zero(topo.n_shafts());
        for (int w = 0; w < n; ++w) {
          shaft_torque(topo.wheel_shaft(w)) = p.J_w * acc(w) + in(1 + w) + p.r * f(w);
        }
        for (int d = topo.n_differentials() - 1; d >= 0; --d) {
          const double ta = shaft_torque(dl::Topology::output_shaft(d, 0));
          const double tb = shaft_torque(dl::Topology::output_shaft(d, 1));
          if (!locks.locked(d)) {
            EXPECT_NEAR(ta, tb, 1e-9 * (std::abs(ta) + std::abs(tb) + scale / 100.0))
                << name << " open " << topo.differential(d).name << " splits equally";
          }
          if (d > 0) shaft_torque(topo.input_shaft(d)) = (ta + tb) / topo.differential(d).ratio;
          if (d == 0) {
            EXPECT_NEAR((ta + tb) / topo.differential(0).ratio, in(0) - p.J_e * a_e,
                        1e-9 * (std::abs(in(0)) + std::abs(p.J_e * a_e)));
          }
        }
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 3 * (2 + 8 + 32 + 128));
}

TEST(Model, TransformedCoordinatesEveryLayout) {
  for (const auto& name : dl::builtin_layout_names()) {
    const auto topo = dl::builtin_layout(name);
    for (const auto& locks : all_lock_sets(topo)) {
      const auto m = dl::derive_model(topo, locks, {});
      const std::string what = name + " locks " + dl::format_locks(topo, locks);
      ASSERT_EQ(m.n_states, 1 + topo.n_differentials() - locks.count()) << what;
      EXPECT_TRUE((m.T * m.T_inv).isIdentity(1e-12)) << what;
      // Any allowed wheel-speed vector is reproduced from its states.
      const Eigen::MatrixXd s = dl::constraint_null_basis(topo, locks);
      for (Eigen::Index j = 0; j < s.cols(); ++j) {
        Eigen::VectorXd w(topo.n_wheels());
        for (int i = 0; i < topo.n_wheels(); ++i)
          w(i) = s(topo.wheel_shaft(i), j);
        EXPECT_LT((m.T_inv * m.T * w - w).norm(), 1e-12) << what;
      }
      // The dropped force components move nothing: T G = (T G T_inv) T, except with
      // the 6x6 transfer case locked (2 wheels against 4: that component has a net force).
      const bool tc_locked = name == "6x6" && locks.locked(*topo.find("tc"));
      EXPECT_EQ(m.force_transform_exact, !tc_locked) << what;
      if (m.force_transform_exact) {
        EXPECT_LT(rel_err(m.G_tilde_forces * m.T, m.G_tilde), 1e-12) << what;
      } else {
        EXPECT_GT(rel_err(m.G_tilde_forces * m.T, m.G_tilde), 1e-3) << what;
      }
      // Balanced trees (equal wheel inertias, every wheel at the same depth): the force
      // map is diagonal in transformed coordinates. The 6x6 is not balanced: its
      // average state is weighted (steer wheels 1/4, tandem wheels 1/8).
      if (name != "6x6") {
        const Eigen::MatrixXd off =
            m.G_tilde_forces - Eigen::MatrixXd(m.G_tilde_forces.diagonal().asDiagonal());
        EXPECT_LT(off.cwiseAbs().maxCoeff(), 1e-12 * m.G_tilde_forces.cwiseAbs().maxCoeff())
            << what;
      }
    }
  }
  const auto six = dl::derive_model(dl::builtin_layout("6x6"), {}, {});
  Eigen::RowVectorXd avg(6);
  avg << 0.125, 0.125, 0.125, 0.125, 0.25, 0.25;
  EXPECT_LT((six.T.row(0) - avg).norm(), 1e-15);
  EXPECT_EQ(six.state_names,
            (std::vector<std::string>{"avg", "tc", "iw_steer", "ia", "iw_front", "iw_rear"}));
}

TEST(Model, BadParametersAndInconsistentRatiosThrow) {
  const auto topo = dl::builtin_layout("6x4");
  EXPECT_THROW((void)dl::derive_model(topo, {}, {0.0, 50.0, 0.5}), difflock::InputError);
  EXPECT_THROW((void)dl::derive_model(topo, {}, {1.0, -1.0, 0.5}), difflock::InputError);
  EXPECT_THROW((void)dl::derive_model(topo, {}, {1.0, 50.0, std::nan("")}), difflock::InputError);
  // Front IW 3.42, rear IW 4.0: wheels cannot roll together; the transformed model refuses.
  dl::DifferentialSpec ia{"ia", 1.0, 0.6, {"f", "r"}, {}, {}};
  dl::DifferentialSpec f{"f", 3.42, 0.6, {"wheel1", "wheel2"}, {}, {}};
  dl::DifferentialSpec r{"r", 4.0, 0.6, {"wheel3", "wheel4"}, {}, {}};
  const dl::Topology odd("odd", "ia", {ia, f, r});
  try {
    (void)dl::derive_model(odd, {}, {});
    FAIL();
  } catch (const difflock::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("different total ratios"), std::string::npos);
  }
}
