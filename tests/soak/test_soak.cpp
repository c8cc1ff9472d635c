// Soak: for every controller the build provides, N seeded random gravel roads (profile
// seeds, mean, spread, grade, entry speed, sensor noise seed) each with a random tuning
// drawn from the controller's thesis grid ranges, run closed loop through the sim
// single-run API. Must hold for every run: no crash (the process survives), no NaN (the
// plant never goes non-finite; a synchronized run has finite window metrics), every
// failure classified (one of the known reasons). The failure rate per controller and
// reason is printed and written to DIFFLOCK_BINARY_DIR/soak_report.json. Runs that never
// activate (the random road never spun a wheel out, so there was nothing to synchronize)
// are counted apart: they are neither a success nor a failure of the controller, and the
// failure rate is over the runs that activated.
//
// Deterministic: run i of controller c uses seed mix(c, i) whatever the thread count.
//   DIFFLOCK_SOAK_RUNS  runs per controller (default 2000)
//   DIFFLOCK_SOAK_JOBS  worker threads (default: hardware concurrency)
//   DIFFLOCK_SOAK_SET   extra KEY=VALUE overrides for every run, space-separated
//   DIFFLOCK_SOAK_LIST  an outcome (e.g. aborted:timeout): print the overrides of the first
//                       runs ending with it, to rerun one with `difflock simulate --set ...`
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "difflock/common/error.hpp"
#include "difflock/sim/metrics.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/sim_config.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/study/grid.hpp"

namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class Draw {
 public:
  explicit Draw(std::uint64_t seed) : s_(seed) {}
  double uniform(double lo, double hi) {
    s_ = splitmix(s_);
    return lo + (hi - lo) * static_cast<double>(s_ >> 11) * 0x1.0p-53;
  }
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  std::uint64_t integer(std::uint64_t n) {
    s_ = splitmix(s_);
    return s_ % n;
  }

 private:
  std::uint64_t s_;
};

std::string fmt(double x) {
  std::ostringstream s;
  s << std::setprecision(17) << x;
  return s.str();
}

std::vector<std::string> random_overrides(const std::string& controller, std::uint64_t seed) {
  Draw d(seed);
  std::vector<std::string> o = {
      "sim.controller=" + controller,
      "road.gravel_seed_left=" + std::to_string(d.integer(1000000007ULL)),
      "road.gravel_seed_right=" + std::to_string(d.integer(1000000007ULL)),
      "road.gravel_mean=" + fmt(d.uniform(0.10, 0.35)),
      "road.gravel_std=" + fmt(d.uniform(0.10, 0.40)),
      "road.grade_percent=" + fmt(d.uniform(0.0, 15.0)),
      "scenario.entry_speed_kmh=" + fmt(d.uniform(10.0, 20.0)),
      "sensors.seed=" + std::to_string(d.integer(1000000007ULL)),
  };
  // A tuning from the controller's study grid (configs/grids/thesis_<controller>.toml,
  // Tables 4.2/4.3 as scaled in control/tuning_types.hpp), each axis's range read from the
  // compiled-in grid and widened by a factor of 2 each way so poor tunings are visited too:
  // log-uniform for the log-spaced weights (LQR, MPC), uniform for the SMC's linear k grid.
  // The grid's fixed overrides (LQR integrals, Q_SMC, phi) are applied as the study does.
  const difflock::study::Grid grid = difflock::study::builtin_grid("thesis_" + controller);
  for (const auto& [key, value] : grid.fixed)
    o.push_back(key + "=" + fmt(value));
  for (const auto& axis : grid.axes) {
    const auto [lo, hi] = std::minmax_element(axis.values.begin(), axis.values.end());
    o.push_back(axis.key + "=" +
                fmt(controller == "smc" ? d.uniform(0.5 * *lo, 2.0 * *hi)
                                        : d.log_uniform(0.5 * *lo, 2.0 * *hi)));
  }
  // Extra overrides for every run, separated by spaces (e.g. to compare supervisor settings).
  if (const char* extra = std::getenv("DIFFLOCK_SOAK_SET"); extra != nullptr) {
    std::istringstream words(extra);
    for (std::string w; words >> w;)
      o.push_back(w);
  }
  return o;
}

const std::set<std::string>& known_failures() {
  static const std::set<std::string> k = {"timeout",
                                          "stopped",
                                          "road_end",
                                          "stalled",
                                          "never_activated",
                                          "aborted:timeout",
                                          "aborted:wheel_speed_fault",
                                          "aborted:speed_fault",
                                          "aborted:lock_switch_fault",
                                          "aborted:actuator_fault",
                                          "aborted:controller_fault",
                                          "aborted:spin_gone",
                                          "aborted:not_synchronized"};
  return k;
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

struct Tally {
  int runs = 0;
  int synchronized = 0;
  int never_activated = 0;  ///< nothing to synchronize: not counted as a failure
  std::map<std::string, int> failures;
  std::vector<std::string> violations;  // broken invariants (must stay empty)
  double seconds = 0.0;
};

/// Whether `controller` can be prepared in this build (the controller core may be absent).
bool available(const std::string& controller) {
  try {
    difflock::ConfigDocument doc = difflock::sim::load_scenario("gravel");
    difflock::sim::apply_overrides(doc, {"sim.controller=" + controller});
    (void)difflock::sim::prepare(doc);
    return true;
  } catch (const difflock::InputError&) {
    return false;
  }
}

Tally soak(const std::string& controller, std::uint64_t controller_index, int runs, int jobs) {
  Tally tally;
  std::mutex m;
  std::atomic<int> next{0};
  const auto t0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (int i = next++; i < runs; i = next++) {
      const std::uint64_t seed =
          splitmix(controller_index * 0x100000000ULL + static_cast<std::uint64_t>(i));
      const std::vector<std::string> over = random_overrides(controller, seed);
      std::string outcome;
      std::string violation;
      try {
        difflock::ConfigDocument doc = difflock::sim::load_scenario("gravel");
        difflock::sim::apply_overrides(doc, over);
        const auto prep = difflock::sim::prepare(doc);
        const auto r =
            difflock::sim::run(prep, {.record_trace = false, .measure_controller_time = false});
        const auto& mt = r.metrics;
        outcome = difflock::sim::failure_reason(mt);
        if (mt.synchronized) {
          for (double x : {mt.t_sync_s, mt.v_loss_mps, mt.jerk_rms_mps3, mt.brake_impulse_Nms,
                           mt.engine_impulse_Nms, mt.shock_energy_J, mt.peak_yaw_moment_Nm,
                           mt.peak_brake_torque_Nm, mt.peak_brake_request_Nm}) {
            if (!std::isfinite(x)) violation = "synchronized run with a non-finite metric";
          }
        } else if (outcome == "plant:non_finite") {
          violation = "plant state became non-finite";
        } else if (known_failures().count(outcome) == 0) {
          violation = "unclassified failure '" + outcome + "'";
        }
      } catch (const std::exception& e) {
        outcome = "exception";
        violation = std::string("exception: ") + e.what();
      }
      std::lock_guard<std::mutex> lock(m);
      ++tally.runs;
      if (outcome.empty()) {
        ++tally.synchronized;
      } else if (outcome == "never_activated") {
        ++tally.never_activated;
      } else {
        ++tally.failures[outcome];
      }
      if (const char* list = std::getenv("DIFFLOCK_SOAK_LIST");
          list != nullptr && outcome == list && tally.failures[outcome] <= 5) {
        std::string args;
        for (const auto& s : over)
          args += " --set " + s;
        std::cout << "soak " << controller << " run " << i << " " << outcome << ":" << args << "\n";
      }
      if (!violation.empty()) {
        std::string args;
        for (const auto& s : over)
          args += " --set " + s;
        tally.violations.push_back("run " + std::to_string(i) + ": " + violation + " (" + args +
                                   ")");
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j)
    pool.emplace_back(worker);
  for (auto& t : pool)
    t.join();
  tally.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return tally;
}

}  // namespace

TEST(Soak, RandomGravelRoadsAndTuningsPerController) {
  const int runs = env_int("DIFFLOCK_SOAK_RUNS", 2000);
  const int jobs = std::max(
      1, env_int("DIFFLOCK_SOAK_JOBS", static_cast<int>(std::thread::hardware_concurrency())));
  std::ostringstream json;
  json << "{\n  \"runs_per_controller\": " << runs << ",\n  \"controllers\": {";
  bool first = true;
  int tested = 0;
  const auto& names = difflock::sim::controller_names();
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& name = names[c];
    if (name == "none" || !available(name)) continue;
    ++tested;
    const Tally t = soak(name, c, runs, jobs);
    EXPECT_EQ(t.runs, runs);
    EXPECT_TRUE(t.violations.empty())
        << name << ": " << t.violations.size()
        << " violations, first: " << (t.violations.empty() ? "" : t.violations.front());
    const int activated = t.runs - t.never_activated;
    const double rate =
        activated > 0 ? 1.0 - static_cast<double>(t.synchronized) / static_cast<double>(activated)
                      : 0.0;
    std::cout << "soak " << name << ": " << t.runs << " runs in " << std::fixed
              << std::setprecision(1) << t.seconds << " s, " << t.never_activated
              << " never activated, failure rate of the " << activated << " activated "
              << std::setprecision(3) << rate;
    for (const auto& [reason, n] : t.failures)
      std::cout << ", " << reason << " " << n;
    std::cout << "\n";
    json << (first ? "" : ",") << "\n    \"" << name << "\": {\"runs\": " << t.runs
         << ", \"synchronized\": " << t.synchronized
         << ", \"never_activated\": " << t.never_activated << ", \"activated\": " << activated
         << ", \"failure_rate\": " << rate << ", \"wall_s\": " << t.seconds << ", \"failures\": {";
    bool f1 = true;
    for (const auto& [reason, n] : t.failures) {
      json << (f1 ? "" : ", ") << "\"" << reason << "\": " << n;
      f1 = false;
    }
    json << "}, \"violations\": " << t.violations.size() << "}";
    first = false;
  }
  json << "\n  }\n}\n";
  std::ofstream(std::string(DIFFLOCK_BINARY_DIR) + "/soak_report.json") << json.str();
  if (tested == 0) GTEST_SKIP() << "no controller besides 'none' is available in this build";
}
