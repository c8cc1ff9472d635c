// Corpus of bad invocations (issue 12): every one must be refused the same way, whatever
// the input: exit status 2, exactly one short line on stderr naming the key or the file,
// nothing on stdout, no output directory or staging directory created and no file that
// existed before touched. The table is data: a new case is one row.
//
// Rows cover the TOML pre-parse limits (file size, dotted-key depth, nesting, token
// length), integer conversions of huge or tiny values, inputs that would allocate beyond
// the stated limits, the physical range of keys of every table, the cross-key checks, the
// empty scenario, the friction map CSV (binary content, BOM, changed content) and the
// sweep's refusal of a --set of a swept key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "difflock/test/cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

using difflock::test::read_file;
using difflock::test::write_file;

struct File {
  std::string name;
  std::string text;
};

struct Case {
  std::string name;         ///< test directory name
  std::vector<File> files;  ///< written into the case's directory first
  std::string args;         ///< "{d}" is the case's directory
  std::string expected;     ///< substring of the one stderr line; "{d}" as in args
};

std::string expand(std::string s, const fs::path& d) {
  for (std::size_t at; (at = s.find("{d}")) != std::string::npos;)
    s.replace(at, 3, d.string());
  return s;
}

std::string sim(const std::string& sets) {
  return "simulate " + sets + " --out {d}/out";
}

std::string set(const std::string& kv) {
  return sim("--set " + kv);
}

std::string gravel(const std::string& kv) {
  return sim("--set road.type=gravel --set " + kv);
}

std::string scenario_file(const std::string& body) {
  return "base = \"split-mu\"\n" + body;
}

std::string map_scenario(const std::string& csv_name) {
  return scenario_file("[road]\ntype = \"map\"\nmap_file = \"" + csv_name + "\"\n");
}

std::string dotted_key(std::size_t components) {
  std::string k = "a";
  for (std::size_t i = 1; i < components; ++i)
    k += ".a";
  return k;
}

std::string binary_bytes(std::size_t n) {
  std::string b(n, '\0');
  unsigned x = 12345;
  for (char& c : b) {
    x = x * 1103515245u + 12345u;  // a fixed LCG: deterministic "random" bytes
    c = static_cast<char>(x >> 23);
  }
  return b;
}

std::vector<Case> corpus() {
  const std::string header = "distance_m,mu_left,mu_right\n";
  std::vector<Case> c = {
      // 1. TOML limits, checked before toml++ sees the text.
      {"deep_key",
       {{"deep.toml", dotted_key(50000) + " = 1\n"}},
       sim("--scenario {d}/deep.toml"),
       "{d}/deep.toml:1: dotted key of more than 16 components"},
      {"deep_key_line",
       {{"k.toml", "base = \"split-mu\"\n\n" + dotted_key(40) + " = 1\n"}},
       sim("--scenario {d}/k.toml"),
       "{d}/k.toml:3: dotted key of more than 16"},
      {"deep_header",
       {{"h.toml", "[" + dotted_key(17) + "]\n"}},
       sim("--scenario {d}/h.toml"),
       "{d}/h.toml:1: dotted key"},
      {"huge_file",
       {{"big.toml", std::string((1 << 20) + 1, '#')}},
       sim("--scenario {d}/big.toml"),
       "{d}/big.toml: file is 1048577 bytes; a configuration is at most 1048576"},
      {"deep_arrays",
       {{"n.toml", "base = \"split-mu\"\n[sim]\nx = " + std::string(5000, '[') +
                       std::string(5000, ']') + "\n"}},
       sim("--scenario {d}/n.toml"),
       "{d}/n.toml:3: nested deeper than 16"},
      {"deep_inline_tables",
       {{"t.toml", "a = " + std::string(40, '{') + "\n"}},
       sim("--scenario {d}/t.toml"),
       "{d}/t.toml:1: nested deeper than 16"},
      {"long_bare_key",
       {{"l.toml", std::string(300, 'k') + " = 1\n"}},
       sim("--scenario {d}/l.toml"),
       "{d}/l.toml:1: key or value longer than 256 characters"},
      {"set_deep_key", {}, set(dotted_key(50000) + "=1"), "--set: key 'a.a.a"},
      {"set_deep_value",
       {},
       set("sim.duration_s=" + std::string(100, '[')),
       "--set: key 'sim.duration_s': value: nested deeper than 16"},
      {"set_bad_key_chars", {}, set("'truck.mass kg=1'"), "--set: key 'truck.mass kg'"},
      {"set_no_equals", {}, set("truck.mass_kg"), "--set: key 'truck.mass_kg': expected KEY=VALUE"},
      {"syntax_error",
       {{"s.toml", "base = \"split-mu\"\n[sim]\nh_s = = 1\n"}},
       sim("--scenario {d}/s.toml"),
       "{d}/s.toml:3: TOML syntax error"},
      {"quoted_key_newline",
       {{"q.toml", "base = \"split-mu\"\n[sim]\n\"a\\nb\" = 1\n"}},
       sim("--scenario {d}/q.toml"),
       "{d}/q.toml:3: key 'sim.a\\x0ab': unknown key"},

      // 2. Integer conversions: huge values never reach lround.
      {"brake_dead_time_huge",
       {},
       set("truck.brake_dead_time_s=1e308"),
       "--set:1: key 'truck.brake_dead_time_s': expected a number in [0, 0.5]"},
      {"engine_dead_time_huge",
       {},
       set("truck.engine_dead_time_s=1e308"),
       "--set:1: key 'truck.engine_dead_time_s'"},
      {"h_tiny", {}, set("sim.h_s=1e-300"), "--set:1: key 'sim.h_s': expected a number in [1e-05"},
      {"ecu_period_huge", {}, set("sim.ecu_period_s=1e300"), "--set:1: key 'sim.ecu_period_s'"},
      {"trace_decimation_float",
       {},
       set("sim.trace_decimation=1e300"),
       "--set:1: key 'sim.trace_decimation'"},
      {"brake_window_huge",
       {},
       set("monitor.brake_window_s=1e308"),
       "--set:1: key 'monitor.brake_window_s'"},
      {"persist_huge",
       {},
       set("monitor.brake_persist_s=1e308"),
       "--set:1: key 'monitor.brake_persist_s'"},
      {"gear_huge", {}, set("scenario.gear=10000000000"), "--set:1: key 'scenario.gear'"},
      {"gear_beyond_box", {}, set("scenario.gear=13"), "--set:1: key 'scenario.gear'"},
      {"seed_float", {}, set("sensors.seed=1e30"), "--set:1: key 'sensors.seed'"},

      // 3. Allocation sizes.
      {"gravel_length_huge",
       {},
       gravel("road.gravel_length_m=1e9"),
       "--set:1: key 'road.gravel_length_m'"},
      {"gravel_spacing_tiny",
       {},
       gravel("road.gravel_spacing_m=1e-300"),
       "--set:1: key 'road.gravel_spacing_m'"},
      {"gravel_samples",
       {},
       gravel("road.gravel_length_m=1e5 --set road.gravel_spacing_m=0.01"),
       "--set:1: key 'road.gravel_length_m': gravel_length_m / gravel_spacing_m + gravel_window"},
      {"gravel_window_huge",
       {},
       gravel("road.gravel_window=100000000"),
       "--set:1: key 'road.gravel_window'"},
      {"trace_rows",
       {},
       set("sim.duration_s=3600 --set sim.trace_decimation=1"),
       "--set:1: key 'sim.trace_decimation': sim.duration_s / (sim.h_s * sim.trace_decimation)"},
      {"grid_too_many",
       {{"g.toml",
         "[[axis]]\nkey = \"smc.k1\"\nmin = 1\nmax = 2\nn = 101\nspacing = \"linear\"\n"
         "[[axis]]\nkey = \"smc.k2\"\nmin = 1\nmax = 2\nn = 101\nspacing = \"linear\"\n"
         "[[axis]]\nkey = \"smc.k3\"\nmin = 1\nmax = 2\nn = 101\nspacing = \"linear\"\n"}},
       "sweep --controller smc --grid {d}/g.toml --out {d}/out",
       "{d}/g.toml: key 'smc.k3': grid has more than 1000000 tunings"},
      {"grid_axis_n",
       {{"g.toml",
         "[[axis]]\nkey = \"smc.k1\"\nmin = 1\nmax = 2\nn = 20000\nspacing = \"linear\"\n"}},
       "sweep --controller smc --grid {d}/g.toml --out {d}/out",
       "{d}/g.toml:5: key 'axis[0] (smc.k1).n'"},

      // 4. Physical ranges, at least one key of every table.
      {"mass_huge", {}, set("truck.mass_kg=1e308"), "--set:1: key 'truck.mass_kg'"},
      {"cg_height", {}, set("truck.cg_height_m=100"), "--set:1: key 'truck.cg_height_m'"},
      {"tire_stiffness_huge",
       {},
       set("truck.tire_longitudinal_stiffness_Npm=1e308"),
       "--set:1: key 'truck.tire_longitudinal_stiffness_Npm'"},
      // A key of the plant before issue 13 that no longer has a meaning is refused.
      {"removed_relaxation_length",
       {},
       set("truck.relaxation_length_m=0.6"),
       "--set:1: key 'truck.relaxation_length_m': no longer exists"},
      {"removed_brake_zero_speed",
       {},
       set("truck.brake_zero_speed_radps=0.5"),
       "--set:1: key 'truck.brake_zero_speed_radps': no longer exists"},
      {"wheel_radius_huge",
       {},
       set("truck.wheel_radius_m=1e308"),
       "--set:1: key 'truck.wheel_radius_m'"},
      {"brake_capacity_zero",
       {},
       set("truck.brake_capacity_Nm=0"),
       "--set:1: key 'truck.brake_capacity_Nm'"},
      {"gravity_zero", {}, set("truck.gravity_mps2=0"), "--set:1: key 'truck.gravity_mps2'"},
      {"efficiency",
       {},
       set("truck.gearbox_efficiency=2"),
       "--set:1: key 'truck.gearbox_efficiency'"},
      {"no_gears",
       {},
       set("truck.gear_ratios=[]"),
       "--set:1: key 'truck.gear_ratios': needs 1..32"},
      {"gear_ratio_negative",
       {},
       set("truck.gear_ratios=[-1.0]"),
       "--set:1: key 'truck.gear_ratios'"},
      {"curve_torque_huge",
       {},
       set("truck.engine_curve_Nm=[1e9,1,1,1,1]"),
       "--set:1: key 'truck.engine_curve_Nm': element 0"},
      {"grade", {}, set("road.grade_percent=-100"), "--set:1: key 'road.grade_percent'"},
      {"gravel_mean_huge",
       {},
       gravel("road.gravel_mean=-1e308"),
       "--set:1: key 'road.gravel_mean'"},
      {"gravel_mean_mu5",
       {},
       gravel("road.gravel_mean=5"),
       "--set:1: key 'road.gravel_mean': expected a number in [0, 2]"},
      {"gravel_std", {}, gravel("road.gravel_std=1e308"), "--set:1: key 'road.gravel_std'"},
      {"start_huge", {}, set("road.start_m=1e308"), "--set:1: key 'road.start_m'"},
      {"noise_huge",
       {},
       set("sensors.wheel_speed_noise_radps=1e308"),
       "--set:1: key 'sensors.wheel_speed_noise_radps'"},
      {"speed_noise_huge",
       {},
       set("sensors.speed_noise_mps=1e308"),
       "--set:1: key 'sensors.speed_noise_mps'"},
      {"entry_speed_huge",
       {},
       set("scenario.entry_speed_kmh=1e308"),
       "--set:1: key 'scenario.entry_speed_kmh'"},
      {"x0_huge", {}, set("scenario.x0_m=1e308"), "--set:1: key 'scenario.x0_m'"},
      {"duration_huge", {}, set("sim.duration_s=1e9"), "--set:1: key 'sim.duration_s'"},
      {"stop_speed", {}, set("sim.stop_speed_mps=100"), "--set:1: key 'sim.stop_speed_mps'"},
      {"clutch_ub_huge",
       {},
       set("clutch.omega_ub_radps=1e308"),
       "--set:1: key 'clutch.omega_ub_radps'"},
      {"clutch_engage_time", {}, set("clutch.t_engage_s=100"), "--set:1: key 'clutch.t_engage_s'"},
      {"driver_gain_huge",
       {},
       set("driver.kp_Nm_per_mps=1e308"),
       "--set:1: key 'driver.kp_Nm_per_mps'"},
      {"supervisor_timeout",
       {},
       set("supervisor.timeout_s=1e308"),
       "--set:1: key 'supervisor.timeout_s'"},
      {"supervisor_speed",
       {},
       set("supervisor.max_speed_mps=1e308"),
       "--set:1: key 'supervisor.max_speed_mps'"},
      {"lqr_weight", {}, set("lqr.q1=1e300"), "--set:1: key 'lqr.q1'"},
      {"mpc_weight", {}, set("mpc.q1=1e300"), "--set:1: key 'mpc.q1'"},
      {"smc_phi", {}, set("smc.phi_radps=1e308"), "--set:1: key 'smc.phi_radps'"},
      {"smc_eps_zero", {}, set("smc.effort_eps=0"), "--set:1: key 'smc.effort_eps'"},
      {"estimator_r_zero", {}, set("estimator.r_speed=0"), "--set:1: key 'estimator.r_speed'"},
      {"estimator_q_huge",
       {},
       set("estimator.q_force=[1e300,1,1,1]"),
       "--set:1: key 'estimator.q_force'"},
      {"monitor_tol_huge",
       {},
       set("monitor.engine_abs_tol_Nm=1e308"),
       "--set:1: key 'monitor.engine_abs_tol_Nm'"},
      {"engine_mode", {}, set("engine.mode=turbo"), "--set:1: key 'engine.mode'"},
      {"fault_time_huge", {}, set("faults.brake_t_s=1e308"), "--set:1: key 'faults.brake_t_s'"},
      {"fault_bias", {}, set("faults.speed_bias_mps=1000"), "--set:1: key 'faults.speed_bias_mps'"},
      {"in_file_range",
       {{"r.toml", scenario_file("[truck]\n\ntire_contact_length_m = 1e308\n")}},
       sim("--scenario {d}/r.toml"),
       "{d}/r.toml:4: key 'truck.tire_contact_length_m'"},
      {"layout_ratio",
       {{"lay.toml",
         "[driveline]\nroot = \"ia\"\n[driveline.differentials.ia]\nratio = 1e308\n"
         "out_a = \"wheel1\"\nout_b = \"wheel2\"\n"}},
       "analyze model --layout {d}/lay.toml",
       "{d}/lay.toml:4: key 'driveline.differentials.ia.ratio'"},
      {"coupling_points_huge",
       {},
       "analyze coupling --points 2000000000 --out {d}/out",
       "command line: key '--points': needs 2..100000 points"},
      {"coupling_k_range",
       {},
       "analyze coupling --k-max 1e300 --out {d}/out",
       "command line: key '--k-min': needs 1e-9 <= --k-min < --k-max <= 1e9"},
      {"model_inertia",
       {},
       "analyze observability --set model.J_w=1e308",
       "--set:1: key 'model.J_w'"},

      // 5. Cross-key checks.
      {"curve_lengths",
       {},
       set("truck.engine_curve_Nm=[1000,2000]"),
       "--set:1: key 'truck.engine_curve_Nm': has 2 points but engine_curve_rpm has 5"},
      {"curve_lengths_file",
       {{"c.toml", scenario_file("[truck]\nengine_curve_rpm = [600.0, 2100.0]\n")}},
       sim("--scenario {d}/c.toml"),
       "key 'truck.engine_curve_Nm': has 5 points but engine_curve_rpm has 2"},
      {"steer_load",
       {},
       set("truck.mass_kg=5000 --set truck.steer_axle_load_kg=7000"),
       "key 'truck.steer_axle_load_kg': must be less than mass_kg"},
      {"cg_over_wheelbase",
       {},
       set("truck.cg_height_m=2.9 --set truck.wheelbase_m=2.5"),
       "key 'truck.cg_height_m': must be less than wheelbase_m"},
      {"clutch_window",
       {},
       set("clutch.omega_lb_radps=2 --set clutch.omega_ub_radps=1"),
       "key 'clutch.omega_ub_radps': must be greater than omega_lb_radps"},
      {"supervisor_window",
       {},
       set("supervisor.omega_lb_radps=2 --set supervisor.omega_ub_radps=1"),
       "key 'supervisor.omega_ub_radps': must be greater than omega_lb_radps"},
      {"h_divides_ts",
       {},
       set("sim.h_s=0.003"),
       "key 'sim.h_s': the plant step 0.0030000000000000001 s must divide"},
      {"dead_time_steps",
       {},
       set("truck.brake_dead_time_s=0.0105"),
       "key 'truck.brake_dead_time_s': 0.0105 s must be a whole number of plant steps"},
      {"dead_time_delay_line",
       {},
       set("sim.h_s=0.0001 --set truck.engine_dead_time_s=0.06"),
       "key 'truck.engine_dead_time_s': 0.06 s is 600 plant steps"},
      {"dead_time_monitor",
       {},
       set("truck.brake_dead_time_s=0.3"),
       "key 'truck.brake_dead_time_s': 0.3 s is longer than the actuator monitor's 16 ECU ticks"},
      {"brake_window_ticks",
       {},
       set("monitor.brake_window_s=2.0"),
       "key 'monitor.brake_window_s': must span 4..128 ECU ticks"},
      {"gravel_length_vs_spacing",
       {},
       gravel("road.gravel_length_m=1 --set road.gravel_spacing_m=5"),
       "key 'road.gravel_length_m': must be at least gravel_spacing_m"},

      {"duration_below_ts",
       {},
       set("sim.duration_s=0.001"),
       "--set:1: key 'sim.duration_s': must be at least one ECU period"},
      {"engine_cannot_hold",
       {},
       set("scenario.gear=12 --set road.grade_percent=30"),
       "key 'scenario.entry_speed_kmh': in gear 12 the engine cannot hold"},
      {"engine_cannot_hold_names_the_combination",
       {},
       set("scenario.gear=12 --set road.grade_percent=30"),
       "(with scenario.gear = 12, road.grade_percent = 30, road.approach_surface = dry"},

      {"fault_after_the_end",
       {},
       set("faults.brake=stuck_full --set faults.brake_t_s=40"),
       "--set:1: key 'faults.brake_t_s': the fault starts at 40 s, at or after the end of the run"},

      // 6. Empty scenarios.
      {"empty_file",
       {{"e.toml", ""}},
       sim("--scenario {d}/e.toml"),
       "{d}/e.toml: empty: nothing to run (set base = \"split-mu\" or tables)"},
      {"comments_only",
       {{"e.toml", "# nothing\n\n   # here\n"}},
       sim("--scenario {d}/e.toml"),
       "{d}/e.toml: empty: nothing to run"},

      // 8. The message names what the user wrote.
      {"unknown_table_in_set", {}, set("nosuch.key=1"), "--set:1: key 'nosuch': unknown key"},
      {"unknown_table_in_file",
       {{"u.toml", scenario_file("[nosuch]\nkey = 1\n")}},
       sim("--scenario {d}/u.toml"),
       "{d}/u.toml:2: key 'nosuch': unknown key"},
      {"missing_scenario", {}, sim("--scenario {d}/absent.toml"), "absent.toml"},

      // 9., 10. Friction map CSV.
      {"map_binary",
       {{"bin.csv", binary_bytes(10 << 20)}, {"m.toml", map_scenario("bin.csv")}},
       sim("--scenario {d}/m.toml"),
       "{d}/bin.csv:1: expected the header"},
      {"map_bom_bad_row",
       {{"bom.csv", "\xEF\xBB\xBF" + header + "0,0.5,x\n"}, {"m.toml", map_scenario("bom.csv")}},
       sim("--scenario {d}/m.toml"),
       "{d}/bom.csv:2: key 'mu_right': expected a number, got 'x'"},
      {"map_mu5",
       {{"mu.csv", header + "0,5,0.5\n"}, {"m.toml", map_scenario("mu.csv")}},
       sim("--scenario {d}/m.toml"),
       "{d}/mu.csv:2: key 'mu_left': must be <= 2"},
      {"map_control_chars",
       {{"ctl.csv", header + "0,0.5,\x01\x02\x1b[2J\n"}, {"m.toml", map_scenario("ctl.csv")}},
       sim("--scenario {d}/m.toml"),
       "{d}/ctl.csv:2: key 'mu_right': expected a number, got '\\x01\\x02\\x1b[2J'"},
      {"map_changed",
       {{"ok.csv", header + "0,0.5,0.5\n"},
        {"m.toml", scenario_file("[road]\ntype = \"map\"\nmap_file = \"ok.csv\"\n"
                                 "map_fnv1a = \"0123456789abcdef\"\n")}},
       sim("--scenario {d}/m.toml"),
       "{d}/m.toml:5: key 'road.map_fnv1a': the friction map"},
      {"map_missing",
       {{"m.toml", map_scenario("gone.csv")}},
       sim("--scenario {d}/m.toml"),
       "gone.csv"},

      // 7. A --set of a swept key is refused, naming both.
      {"sweep_set_swept",
       {{"g.toml", "controller = \"smc\"\n[[axis]]\nkey = \"smc.k1\"\nvalues = [1.0, 2.0]\n"}},
       "sweep --controller smc --grid {d}/g.toml --set smc.k1=5 --out {d}/out",
       "--set: key 'smc.k1': is swept by the grid {d}/g.toml"},
      {"sweep_bad_axis_value",
       {{"g.toml", "[[axis]]\nkey = \"truck.mass_kg\"\nvalues = [26000.0, 1e308]\n"}},
       "sweep --controller none --grid {d}/g.toml --set sim.duration_s=0.5 --out {d}/out",
       "{d}/g.toml: key 'truck.mass_kg': expected a number in [3500, 100000]"},
  };
  return c;
}

/// Entries a failed command may have left in `dir` beyond its inputs: the output directory
/// or a hidden staging directory.
std::vector<std::string> leftovers_in(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n == "out" || n.starts_with(".")) found.push_back(n);
  }
  return found;
}

}  // namespace

TEST(CliBadInputCorpus, HasAtLeastSixtyCases) {
  EXPECT_GE(corpus().size(), 60U);
}

TEST(CliBadInputCorpus, EveryBadInvocationIsRefusedWithOneLineNamingTheKeyOrFile) {
  for (const Case& c : corpus()) {
    SCOPED_TRACE(c.name);
    const fs::path d = difflock::test::fresh_dir("test_cli_bad_input_corpus", c.name);
    for (const File& f : c.files)
      write_file(d / f.name, f.text);
    // A file the user had before: refused input must leave it exactly as it was.
    write_file(d / "precious.txt", "keep me\n");
    const difflock::test::CliOutcome o = difflock::test::run_difflock(d, expand(c.args, d));
    const std::string expected = expand(c.expected, d);
    EXPECT_EQ(o.status, 2) << c.args << "\n" << o.err;
    EXPECT_NE(o.err.find(expected), std::string::npos)
        << "expected: " << expected << "\nstderr: " << o.err.substr(0, 2000);
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err.substr(0, 2000);
    EXPECT_TRUE(o.err.ends_with("\n"));
    EXPECT_LT(o.err.size(), 1500U) << "message not length-capped";
    EXPECT_EQ(o.out, "");
    EXPECT_EQ(leftovers_in(d), std::vector<std::string>{});
    EXPECT_EQ(read_file(d / "precious.txt"), "keep me\n");
    for (const File& f : c.files)
      EXPECT_EQ(read_file(d / f.name), f.text) << f.name << " was modified";
  }
}

// 9. A UTF-8 byte order mark (spreadsheet CSV exports) is accepted in a map as in TOML.
TEST(CliInputAccepted, ByteOrderMarkInMapAndScenario) {
  const fs::path d = difflock::test::fresh_dir("test_cli_bad_input_corpus", "bom_accepted");
  write_file(d / "bom.csv",
             "\xEF\xBB\xBF"
             "distance_m,mu_left,mu_right\n0,0.3,0.8\n100,0.3,0.8\n");
  write_file(d / "m.toml", "\xEF\xBB\xBF" + map_scenario("bom.csv") + "[sim]\nduration_s = 1.0\n");
  const auto o = difflock::test::run_difflock(d, "simulate --scenario " + (d / "m.toml").string() +
                                                     " --no-trace --out " + (d / "out").string());
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(fs::exists(d / "out" / "config.toml"));
}

// 10. The resolved config records the map's FNV-1a; a rerun with the same map reproduces the
// run, a rerun after the map changed is refused naming the map and the key.
TEST(CliInputAccepted, ResolvedConfigPinsTheFrictionMapContent) {
  const fs::path d = difflock::test::fresh_dir("test_cli_bad_input_corpus", "map_hash");
  const std::string csv = "distance_m,mu_left,mu_right\n0,0.3,0.8\n100,0.3,0.8\n";
  write_file(d / "map.csv", csv);
  write_file(d / "m.toml", map_scenario("map.csv") + "[sim]\nduration_s = 1.0\n");
  auto o = difflock::test::run_difflock(d, "simulate --scenario " + (d / "m.toml").string() +
                                               " --no-trace --out " + (d / "a").string());
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string config = read_file(d / "a" / "config.toml");
  // FNV-1a 64 of the file's bytes, computed here independently of the reader.
  std::uint64_t h = 14695981039346656037ULL;
  for (const char c : csv) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  EXPECT_NE(config.find(std::string("map_fnv1a = '") + hex + "'"), std::string::npos) << config;

  o = difflock::test::run_difflock(d, "simulate --scenario " + (d / "a" / "config.toml").string() +
                                          " --no-trace --out " + (d / "b").string());
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(read_file(d / "a" / "metrics.json").substr(0, 200),
            read_file(d / "b" / "metrics.json").substr(0, 200));

  write_file(d / "map.csv", "distance_m,mu_left,mu_right\n0,0.3,0.9\n100,0.3,0.8\n");
  o = difflock::test::run_difflock(d, "simulate --scenario " + (d / "a" / "config.toml").string() +
                                          " --no-trace --out " + (d / "c").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("key 'road.map_fnv1a': the friction map " + (d / "map.csv").string() +
                       " has changed"),
            std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(d / "c"));
}

// 7. A --set wins over the grid's [fixed], in the runs and in runs.csv.
TEST(CliInputAccepted, SweepSetWinsOverTheGridsFixedTable) {
  const fs::path d = difflock::test::fresh_dir("test_cli_bad_input_corpus", "sweep_set_wins");
  write_file(d / "g.toml",
             "[[axis]]\nkey = \"sim.stop_speed_mps\"\nvalues = [0.1]\n"
             "[fixed]\n\"sim.hold_after_lock_s\" = 2.5\n");
  const auto o = difflock::test::run_difflock(
      d, "sweep --controller none --grid " + (d / "g.toml").string() +
             " --set sim.duration_s=0.5 --set sim.hold_after_lock_s=0.25 --traces --jobs 1 --out " +
             (d / "out").string());
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string runs = read_file(d / "out" / "runs.csv");
  const std::string head = runs.substr(0, runs.find('\n'));
  const std::string row = runs.substr(runs.find('\n') + 1);
  // Column of sim.hold_after_lock_s in the header; the same cell of the row is the --set.
  std::size_t col = 0;
  for (std::size_t at = 0; at < head.find("sim.hold_after_lock_s"); ++at)
    col += head[at] == ',' ? 1 : 0;
  std::size_t at = 0;
  for (std::size_t k = 0; k < col; ++k)
    at = row.find(',', at) + 1;
  EXPECT_EQ(row.substr(at, row.find(',', at) - at), "0.25") << runs;
  const std::string config = read_file(d / "out" / "traces" / "000" / "config.toml");
  EXPECT_NE(config.find("hold_after_lock_s = 0.25"), std::string::npos) << config;
}
