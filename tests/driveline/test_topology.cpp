// Topology: tree validation, built-in layouts, lock parsing, constraint matrix (2.6)/(2.7).

#include <gtest/gtest.h>

#include <random>

#include "difflock/driveline/topology.hpp"

namespace dl = difflock::driveline;

namespace {

difflock::ConfigDocument doc(const std::string& text) {
  return difflock::parse_config_string(text, "layout.toml");
}

dl::Topology from_text(const std::string& text) {
  const auto d = doc(text);
  const difflock::ConfigTable root(d);
  return dl::from_config(root.table("driveline"));
}

/// The InputError message of from_text(text); fails the test when nothing is thrown.
std::string error_of(const std::string& text) {
  try {
    (void)from_text(text);
  } catch (const difflock::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return {};
}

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

TEST(Topology, SixByFourShaftsAndWheels) {
  const auto t = dl::builtin_layout("6x4");
  ASSERT_EQ(t.n_differentials(), 3);
  EXPECT_EQ(t.n_wheels(), 4);
  EXPECT_EQ(t.n_shafts(), 7);
  EXPECT_EQ(t.differential(0).name, "ia");
  EXPECT_EQ(t.differential(1).name, "iw_front");
  EXPECT_EQ(t.differential(2).name, "iw_rear");
  EXPECT_DOUBLE_EQ(t.differential(0).ratio, 1.0);
  EXPECT_DOUBLE_EQ(t.differential(1).ratio, 3.42);
  EXPECT_EQ(t.input_shaft(0), 0);
  EXPECT_EQ(t.input_shaft(1), 1);
  EXPECT_EQ(t.input_shaft(2), 2);
  for (int w = 0; w < 4; ++w)
    EXPECT_EQ(t.wheel_shaft(w), 3 + w);
  EXPECT_EQ(t.branch_wheels(0, 0), (std::vector<int>{0, 1}));
  EXPECT_EQ(t.branch_wheels(0, 1), (std::vector<int>{2, 3}));
  EXPECT_EQ(t.wheel_parent(3), (std::pair<int, int>{2, 1}));
  EXPECT_EQ(t.shaft_label(1), "ia.a=iw_front.in");
  EXPECT_EQ(t.shaft_label(6), "wheel4");
}

TEST(Topology, BuiltinLayoutsKeepTandemNumbering) {
  for (const auto& name : dl::builtin_layout_names()) {
    const auto t = dl::builtin_layout(name);
    EXPECT_EQ(t.name(), name);
    // Every wheel appears exactly once as a shaft, and shaft indices are distinct.
    std::vector<int> seen(static_cast<std::size_t>(t.n_shafts()), 0);
    for (int w = 0; w < t.n_wheels(); ++w)
      ++seen[static_cast<std::size_t>(t.wheel_shaft(w))];
    for (int d = 1; d < t.n_differentials(); ++d)
      ++seen[static_cast<std::size_t>(t.input_shaft(d))];
    ++seen[0];
    for (int s : seen)
      EXPECT_EQ(s, 1) << name;
    if (name == "4x2") continue;
    const int iw_front = *t.find("iw_front");
    const int iw_rear = *t.find("iw_rear");
    EXPECT_EQ(t.branch_wheels(iw_front, 0), std::vector<int>{0});
    EXPECT_EQ(t.branch_wheels(iw_front, 1), std::vector<int>{1});
    EXPECT_EQ(t.branch_wheels(iw_rear, 0), std::vector<int>{2});
    EXPECT_EQ(t.branch_wheels(iw_rear, 1), std::vector<int>{3});
  }
  EXPECT_EQ(dl::builtin_layout("6x6").n_wheels(), 6);
  EXPECT_EQ(dl::builtin_layout("8x8").n_wheels(), 8);
  EXPECT_EQ(dl::builtin_layout("8x8").differential_names(),
            (std::vector<std::string>{"tc", "ia_steer", "iw_steer1", "iw_steer2", "ia", "iw_front",
                                      "iw_rear"}));
}

TEST(Topology, UnknownLayoutNamed) {
  try {
    (void)dl::builtin_layout("6x5", {"command line", 0, "--layout"});
    FAIL();
  } catch (const difflock::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown driveline layout '6x5'"), std::string::npos);
    EXPECT_EQ(e.where().key, "--layout");
  }
  EXPECT_NE(error_of("[driveline]\nlayout = \"9x9\"\n").find("layout.toml:2"), std::string::npos);
}

TEST(Topology, CustomTreeRoundTrips) {
  const std::string text = R"([driveline]
root = "ia"
[driveline.differentials.ia]
ratio = 1.2
out_a = "iw_rear"
out_b = "iw_front"
[driveline.differentials.iw_front]
ratio = 4.0
out_a = "wheel1"
out_b = "wheel2"
[driveline.differentials.iw_rear]
ratio = 3.0
input_inertia_kgm2 = 0.9
out_a = "wheel4"
out_b = "wheel3"
)";
  const auto t = from_text(text);
  ASSERT_EQ(t.n_differentials(), 3);
  EXPECT_EQ(t.differential(0).name, "ia");
  EXPECT_EQ(t.differential(1).name, "iw_rear");  // pre-order follows out_a first
  EXPECT_DOUBLE_EQ(t.differential(1).input_inertia_kgm2, 0.9);
  EXPECT_EQ(t.wheel_shaft(3), dl::Topology::output_shaft(1, 0));
  toml::table out;
  dl::to_config(t, out);
  toml::table wrapped;
  wrapped.insert_or_assign("driveline", out);
  const auto again = from_text(difflock::to_toml_string(wrapped));
  EXPECT_EQ(again.differential_names(), t.differential_names());
  for (int w = 0; w < 4; ++w)
    EXPECT_EQ(again.wheel_shaft(w), t.wheel_shaft(w));
  EXPECT_TRUE(dl::constraint_matrix(again, {}).isApprox(dl::constraint_matrix(t, {})));
}

TEST(Topology, MalformedTreesRejectedWithLocation) {
  const std::string head = "[driveline]\nroot = \"a\"\n";
  // Non-positive ratio, with line and key.
  auto m = error_of(head +
                    "[driveline.differentials.a]\nratio = 0.0\nout_a = \"wheel1\"\nout_b = "
                    "\"wheel2\"\n");
  EXPECT_NE(m.find("layout.toml:4"), std::string::npos) << m;
  EXPECT_NE(m.find("driveline.differentials.a.ratio"), std::string::npos) << m;
  // Non-positive inertia.
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\ninput_inertia_kgm2 = -1\nout_a = "
               "\"wheel1\"\nout_b = \"wheel2\"\n");
  EXPECT_NE(m.find("input_inertia_kgm2"), std::string::npos) << m;
  // Only one child.
  m = error_of(head + "[driveline.differentials.a]\nratio = 1.0\nout_a = \"wheel1\"\n");
  EXPECT_NE(m.find("out_b"), std::string::npos) << m;
  EXPECT_NE(m.find("two outputs"), std::string::npos) << m;
  // Cycle b -> c -> b, unreachable from the root.
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nout_a = \"wheel1\"\nout_b = \"wheel2\"\n"
               "[driveline.differentials.b]\nratio = 1.0\nout_a = \"c\"\nout_b = \"wheel3\"\n"
               "[driveline.differentials.c]\nratio = 1.0\nout_a = \"b\"\nout_b = \"wheel4\"\n");
  EXPECT_NE(m.find("cycle"), std::string::npos) << m;
  // Root as a child: cycle.
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nout_a = \"b\"\nout_b = \"wheel1\"\n"
               "[driveline.differentials.b]\nratio = 1.0\nout_a = \"a\"\nout_b = \"wheel2\"\n");
  EXPECT_NE(m.find("cycle"), std::string::npos) << m;
  // Child used twice.
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nout_a = \"b\"\nout_b = \"b\"\n"
               "[driveline.differentials.b]\nratio = 1.0\nout_a = \"wheel1\"\nout_b = "
               "\"wheel2\"\n");
  EXPECT_NE(m.find("already an output"), std::string::npos) << m;
  // Duplicate wheel, wheel out of range, unknown child, unknown root.
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nout_a = \"wheel1\"\nout_b = "
               "\"wheel1\"\n");
  EXPECT_NE(m.find("already an output"), std::string::npos) << m;
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nout_a = \"wheel1\"\nout_b = "
               "\"wheel3\"\n");
  EXPECT_NE(m.find("out of range"), std::string::npos) << m;
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nout_a = \"wheel1\"\nout_b = "
               "\"iw_rare\"\n");
  EXPECT_NE(m.find("neither a differential"), std::string::npos) << m;
  m = error_of(
      "[driveline]\nroot = \"x\"\n[driveline.differentials.a]\nratio = 1.0\nout_a = "
      "\"wheel1\"\nout_b = \"wheel2\"\n");
  EXPECT_NE(m.find("root differential 'x'"), std::string::npos) << m;
  EXPECT_NE(m.find("layout.toml:2"), std::string::npos) << m;
  // Unknown key.
  m = error_of(head +
               "[driveline.differentials.a]\nratio = 1.0\nratoi = 2\nout_a = "
               "\"wheel1\"\nout_b = \"wheel2\"\n");
  EXPECT_NE(m.find("ratoi"), std::string::npos) << m;
  // Duplicate names are duplicate TOML tables: a syntax error with its line.
  EXPECT_THROW((void)doc(head + "[driveline.differentials.a]\nratio = 1.0\n"
                                "[driveline.differentials.a]\nratio = 2.0\n"),
               difflock::InputError);
}

TEST(LockSet, ParseNamesNoneAll) {
  const auto t = dl::builtin_layout("6x4");
  EXPECT_EQ(dl::parse_locks(t, "none").count(), 0);
  EXPECT_EQ(dl::parse_locks(t, "all"), dl::LockSet::all(t));
  const auto s = dl::parse_locks(t, "ia, iw_rear");
  EXPECT_TRUE(s.locked(0));
  EXPECT_FALSE(s.locked(1));
  EXPECT_TRUE(s.locked(2));
  EXPECT_EQ(dl::format_locks(t, s), "ia,iw_rear");
  EXPECT_EQ(dl::format_locks(t, {}), "none");
  try {
    (void)dl::parse_locks(t, "ia,iw_rera");
    FAIL();
  } catch (const difflock::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("did you mean 'iw_rear'"), std::string::npos) << m;
    EXPECT_EQ(e.where().key, "--locks");
  }
  EXPECT_THROW((void)dl::parse_locks(t, "ia,ia"), difflock::InputError);
  EXPECT_THROW((void)dl::parse_locks(t, "ia,,iw_rear"), difflock::InputError);
  EXPECT_THROW((void)dl::parse_locks(dl::builtin_layout("4x2"), "ia"), difflock::InputError);
}

TEST(Constraints, SixByFourRowsMatchThesis) {
  const auto t = dl::builtin_layout("6x4");
  const double n_iw = 3.42;
  // All open: (2.6) per differential.
  Eigen::MatrixXd expect(3, 7);
  expect << 1, -0.5, -0.5, 0, 0, 0, 0,          //
      0, 1, 0, -0.5 * n_iw, -0.5 * n_iw, 0, 0,  //
      0, 0, 1, 0, 0, -0.5 * n_iw, -0.5 * n_iw;
  EXPECT_TRUE(dl::constraint_matrix(t, {}).isApprox(expect, 1e-15));
  // IA locked: (2.7) gives two rows.
  const auto c = dl::constraint_matrix(t, dl::parse_locks(t, "ia"));
  ASSERT_EQ(c.rows(), 4);
  Eigen::RowVectorXd r0(7), r1(7);
  r0 << 1, -1, 0, 0, 0, 0, 0;
  r1 << 0, 1, -1, 0, 0, 0, 0;
  EXPECT_TRUE(c.row(0).isApprox(r0));
  EXPECT_TRUE(c.row(1).isApprox(r1));
}

TEST(Constraints, NullBasisAndWheelMapForEveryLayoutAndLockSet) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (const auto& name : dl::builtin_layout_names()) {
    const auto t = dl::builtin_layout(name);
    const Eigen::MatrixXd p = dl::shafts_from_wheels(t);
    for (const auto& locks : all_lock_sets(t)) {
      const Eigen::MatrixXd c = dl::constraint_matrix(t, locks);
      const Eigen::MatrixXd s = dl::constraint_null_basis(t, locks);
      Eigen::FullPivLU<Eigen::MatrixXd> lu(c);
      EXPECT_EQ(lu.rank(), c.rows()) << name;  // full row rank
      EXPECT_EQ(s.cols(), t.n_wheels() - locks.count()) << name;
      EXPECT_LT((c * s).norm(), 1e-13) << name;
      EXPECT_TRUE((s.transpose() * s).isIdentity(1e-13)) << name;
      // Every constrained shaft state is determined by its wheel speeds: omega = P omega_w.
      Eigen::VectorXd z(s.cols());
      for (Eigen::Index i = 0; i < z.size(); ++i)
        z(i) = u(rng);
      const Eigen::VectorXd omega = s * z;
      Eigen::VectorXd wheels(t.n_wheels());
      for (int w = 0; w < t.n_wheels(); ++w)
        wheels(w) = omega(t.wheel_shaft(w));
      EXPECT_LT((p * wheels - omega).norm(), 1e-12 * omega.norm()) << name;
      // Locked: equal outputs; open: input is N times the output mean.
      for (int d = 0; d < t.n_differentials(); ++d) {
        const double a = omega(dl::Topology::output_shaft(d, 0));
        const double b = omega(dl::Topology::output_shaft(d, 1));
        const double in = omega(t.input_shaft(d));
        EXPECT_NEAR(in, t.differential(d).ratio * 0.5 * (a + b), 1e-12 * omega.norm());
        if (locks.locked(d)) {
          EXPECT_NEAR(a, b, 1e-12 * omega.norm()) << name;
        }
      }
    }
  }
}

TEST(LockSet, FromConfigWithLocation) {
  const auto d = doc("[driveline]\nlayout = \"6x4\"\nlocks = \"ia,iw_front\"\n");
  const difflock::ConfigTable root(d);
  const auto table = root.table("driveline");
  const auto topo = dl::from_config(table, false);
  const auto locks = dl::locks_from_config(topo, table, "locks");
  table.finish();
  EXPECT_EQ(dl::format_locks(topo, locks), "ia,iw_front");
  const auto absent = doc("[driveline]\nlayout = \"6x4\"\n");
  const difflock::ConfigTable root2(absent);
  EXPECT_EQ(dl::locks_from_config(topo, root2.table("driveline"), "locks", dl::LockSet::all(topo)),
            dl::LockSet::all(topo));
  const auto bad = doc("[driveline]\nlayout = \"6x4\"\n\nlocks = \"ia,tc\"\n");
  const difflock::ConfigTable root3(bad);
  try {
    (void)dl::locks_from_config(topo, root3.table("driveline"), "locks");
    FAIL();
  } catch (const difflock::InputError& e) {
    EXPECT_EQ(e.where().line, 4);
    EXPECT_EQ(e.where().key, "driveline.locks");
    EXPECT_EQ(e.where().file, "layout.toml");
  }
  // A lock key is unknown to from_config when it finishes the table itself.
  EXPECT_THROW((void)from_text("[driveline]\nlayout = \"6x4\"\nlocks = \"ia\"\n"),
               difflock::InputError);
}
