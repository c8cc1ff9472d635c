#include "difflock/study/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <sstream>

#include "difflock/common/output_dir.hpp"
#include "difflock/plant/sensors.hpp"
#include "difflock/plant/truck_params.hpp"
#include "difflock/sim/sim_config.hpp"

namespace difflock::study {
namespace {

constexpr const char* kRoadsDir = "robustness/roads";

/// SplitMix64 (Steele, Lea, Flood 2014): a stateless hash of (seed, stream, i) gives
/// independent, reproducible draws whatever order the runs are planned or executed in.
std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

struct Draw {
  std::uint64_t state;
  double uniform() {  // [0, 1)
    state = splitmix(state);
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  std::size_t pick(std::size_t n) {
    return std::min(n - 1, static_cast<std::size_t>(uniform() * static_cast<double>(n)));
  }
};

std::uint64_t fnv(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

/// Short decimal text of a sampled value (6 significant digits, the runs.csv column).
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string patch_file(const std::string& side, double length_m) {
  return "patch_" + side + "_" + num(length_m) + "m.csv";
}

/// The gear whose engine speed at `v_mps` is nearest 1500 rpm (the built-in truck).
int gear_for(double v_mps) {
  const plant::TruckParams t;
  int best = 1;
  double best_err = 1e300;
  for (std::size_t g = 0; g < t.gear_ratios.size(); ++g) {
    const double rpm = v_mps / t.wheel_radius_m * t.ia_ratio * t.iw_ratio * t.transfer_case_ratio *
                       t.gear_ratios[g] * 60.0 / (2.0 * std::numbers::pi);
    const double err = std::abs(rpm - 1500.0);
    if (err < best_err) {
      best_err = err;
      best = static_cast<int>(g) + 1;
    }
  }
  return best;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool is_number(const nlohmann::json& m, const char* key) {
  const auto it = m.find(key);
  return it != m.end() && it->is_number();
}

struct Tally {
  std::size_t runs = 0, activated = 0, synchronized = 0, released = 0, within = 0;
  std::vector<double> t_sync, v_loss;
  std::map<std::string, std::size_t> failures;
};

/// The road class of a campaign run: "gravel", "patch" (a short low-µ patch, a friction
/// map) or "split-mu".
std::string road_of(const RunSpec& spec) {
  if (spec.scenario == "gravel") return "gravel";
  for (const auto& o : spec.overrides)
    if (o.key == "road.type" && o.value == "map") return "patch";
  return "split-mu";
}

/// Counts of runs first..first+count of `metrics`; with `plan` and `road`, only the runs on
/// that road class.
Tally tally(const std::vector<nlohmann::json>& metrics, std::size_t first, std::size_t count,
            double t_limit_s, const StudyPlan* plan = nullptr, const std::string& road = {}) {
  Tally t;
  for (std::size_t k = first; k < first + count; ++k) {
    if (plan != nullptr && road_of(plan->specs[k]) != road) continue;
    const auto& m = metrics[k];
    ++t.runs;
    const std::string failure =
        m.contains("failure") && m["failure"].is_string() ? m["failure"].get<std::string>() : "";
    if (failure == "never_activated" || !is_number(m, "t_start_s")) continue;
    ++t.activated;
    if (m.value("synchronized", false)) {
      ++t.synchronized;
      if (is_number(m, "t_sync_s")) {
        const double ts = m["t_sync_s"].get<double>();
        t.t_sync.push_back(ts);
        if (ts <= t_limit_s) ++t.within;
      }
      if (is_number(m, "v_loss_mps")) t.v_loss.push_back(m["v_loss_mps"].get<double>());
    } else {
      if (failure == "aborted:spin_gone") ++t.released;
      ++t.failures[failure.empty() ? "unknown" : failure];
    }
  }
  return t;
}

std::string failures_text(const Tally& t) {
  std::string s;
  for (const auto& [reason, n] : t.failures) {
    if (!s.empty()) s += "; ";
    s += reason + " " + std::to_string(n);
  }
  return s;
}

/// True for the controllers the thesis specifies (the study's lqr, mpc, smc).
bool is_thesis_controller(const StudyDefinition& def, const std::string& controller) {
  return std::find(def.controllers.begin(), def.controllers.end(), controller) !=
         def.controllers.end();
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

const std::string kCampaign = "robustness/";

}  // namespace

Interval wilson_interval(std::size_t k, std::size_t n, double z) {
  if (n == 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  // The bound at an observed 0 or 1 is exactly 0 or 1 (the rounding of centre -+ half is not).
  return {k == 0 ? 0.0 : std::max(0.0, centre - half), k == n ? 1.0 : std::min(1.0, centre + half)};
}

std::vector<RobustnessVariant> robustness_variants(const StudyDefinition& def,
                                                   const RobustnessDefinition& rob) {
  std::vector<RobustnessVariant> out;
  for (const auto& c : sim::controller_names()) {
    if (c == "none") continue;
    const bool thesis = is_thesis_controller(def, c);
    auto add = [&](const std::string& name, Overrides o) {
      out.push_back({name, c, o});
      for (const auto& x : rob.driver_supervision)
        set_override(o, x.key, x.value);
      out.push_back({name + "+driver", c, std::move(o)});
    };
    if (!thesis) {
      add(c, {});  // a controller beyond the thesis: its library defaults
      for (const auto& [suffix, o] : rob.estimator_variants)
        out.push_back({c + suffix, c, o});
      continue;
    }
    const auto study = expand_grid(study_grid(GridKind::rescaled, c));
    add(c, study.at(def.representative_tuning));
    Overrides printed = expand_grid(study_grid(GridKind::printed, c)).at(def.representative_tuning);
    for (const auto& x : def.reproduction_overrides)
      set_override(printed, x.key, x.value);
    add(c + ":thesis", printed);
  }
  return out;
}

void write_robustness_roads(const std::filesystem::path& out_dir, const RobustnessDefinition& rob) {
  const auto dir = out_dir / kRoadsDir;
  std::filesystem::create_directories(dir);
  // Dry approach to 20 m, a patch of ice-like µ = 0.1 on one side (wet asphalt µ = 0.82 on
  // the other), then dry road on both sides; 1 cm ramps keep µ(d) continuous.
  for (const char* side : {"left", "right"}) {
    for (double len : rob.patch_lengths_m) {
      const bool left = std::string(side) == "left";
      auto row = [&](double d, double lo, double hi) {
        return num(d) + "," + num(left ? lo : hi) + "," + num(left ? hi : lo) + "\n";
      };
      std::string text = "distance_m,mu_left,mu_right\n";
      text += row(0.0, 1.0, 1.0);
      text += row(20.0, 1.0, 1.0);
      text += row(20.01, 0.1, 0.82);
      text += row(20.0 + len, 0.1, 0.82);
      text += row(20.01 + len, 1.0, 1.0);
      text += row(1000.0, 1.0, 1.0);
      write_file_atomically(dir / patch_file(side, len), text);
    }
  }
}

Overrides robustness_sample(const std::filesystem::path& out_dir, const RobustnessDefinition& rob,
                            const std::string& stream, const BrakeClass& brakes, std::size_t i,
                            std::string& scenario) {
  Draw r{splitmix(rob.seed ^ fnv(stream)) ^ splitmix(static_cast<std::uint64_t>(i) + 1)};
  Overrides o;
  const double road = r.uniform();
  if (road < 0.5) {
    scenario = "gravel";
    const auto s = static_cast<long long>(1000 + 2 * i);
    o.push_back({"road.gravel_seed_left", std::to_string(s)});
    o.push_back({"road.gravel_seed_right", std::to_string(s + 1)});
  } else if (road < 0.8) {
    scenario = "split-mu";
    const char* low = r.uniform() < 0.5 ? "ice" : "snow";
    const char* high = r.uniform() < 0.5 ? "wet" : "dry";
    const bool mirrored = r.uniform() < 0.5;
    o.push_back({"road.left_surface", mirrored ? high : low});
    o.push_back({"road.right_surface", mirrored ? low : high});
  } else {
    scenario = "split-mu";
    const char* side = r.uniform() < 0.5 ? "left" : "right";
    const double len = rob.patch_lengths_m[r.pick(rob.patch_lengths_m.size())];
    o.push_back({"road.type", "map"});
    o.push_back({"road.map_file", (out_dir / kRoadsDir / patch_file(side, len)).string()});
    o.push_back({"road.map_surface", "dry"});
  }
  const double v_kmh = r.uniform(10.0, 60.0);
  const double grade_max = v_kmh <= 40.0 ? 10.0 : 10.0 - 5.0 * (v_kmh - 40.0) / 20.0;
  o.push_back({"scenario.entry_speed_kmh", num(v_kmh)});
  o.push_back({"scenario.gear", std::to_string(gear_for(v_kmh / 3.6))});
  o.push_back({"road.grade_percent", num(r.uniform(0.0, grade_max))});
  o.push_back({"truck.mass_kg", num(r.uniform(20000.0, 30000.0))});
  const double noise = r.uniform(0.5, 2.0);
  const plant::SensorParams sensors;
  o.push_back({"sensors.wheel_speed_noise_radps", num(noise * sensors.wheel_speed_noise_radps)});
  o.push_back({"sensors.speed_noise_mps", num(noise * sensors.speed_noise_mps)});
  o.push_back({"sensors.seed", std::to_string(100 + i)});
  const double dead = brakes.random ? r.uniform(0.0, 0.05) : brakes.dead_time_s;
  const double lag = brakes.random ? r.uniform(0.01, 0.15) : brakes.lag_s;
  // A dead time is a whole number of plant steps: sampled on a 5 ms grid, a multiple of the
  // default step (2.5 ms) and of 1 ms.
  o.push_back({rob.dead_time_key, num(std::round(dead * 200.0) / 200.0)});
  o.push_back({rob.lag_key, num(lag)});
  return o;
}

void append_robustness_campaign(StudyPlan& plan, const std::filesystem::path& out_dir,
                                const RobustnessDefinition& rob) {
  const auto variants = robustness_variants(plan.definition, rob);
  for (const auto& cls : rob.classes) {
    std::vector<std::pair<std::string, Overrides>> samples;
    for (std::size_t i = 0; i < cls.runs; ++i) {
      std::string scenario;
      Overrides o = robustness_sample(out_dir, rob, "campaign/" + cls.name, cls, i, scenario);
      samples.emplace_back(scenario, std::move(o));
    }
    for (const auto& v : variants) {
      plan.parts.push_back({kCampaign + cls.name + "/" + v.name, plan.specs.size(), 0, true});
      for (std::size_t i = 0; i < samples.size(); ++i) {
        Overrides o = samples[i].second;
        for (const auto& x : v.overrides)
          set_override(o, x.key, x.value);
        char idx[32];
        std::snprintf(idx, sizeof idx, "%03zu", i);
        plan.specs.push_back({"robustness/" + cls.name + "/" + v.name + "/" + idx,
                              samples[i].first,
                              v.controller,
                              std::move(o),
                              {}});
      }
      plan.parts.back().count = plan.specs.size() - plan.parts.back().first;
    }
  }
}

RobustnessVariant best_variant(const StudyPlan& plan, const std::vector<nlohmann::json>& metrics,
                               const RobustnessDefinition& rob) {
  const auto variants = robustness_variants(plan.definition, rob);
  const BrakeClass* random = nullptr;
  for (const auto& c : rob.classes)
    if (c.random) random = &c;
  RobustnessVariant best = variants.front();
  double best_rate = -1.0;
  double best_t = 1e300;
  for (const auto& v : variants) {
    const std::string dir =
        kCampaign + (random ? random->name : rob.classes.front().name) + "/" + v.name;
    for (const auto& p : plan.parts) {
      if (p.dir != dir) continue;
      const Tally t = tally(metrics, p.first, p.count, rob.t_sync_limit_s);
      // The map's own criterion: synchronized within the time limit; ties by median t_sync.
      const double rate =
          t.activated ? static_cast<double>(t.within) / static_cast<double>(t.activated) : 0.0;
      const double tm = t.t_sync.empty() ? 1e300 : median(t.t_sync);
      if (rate > best_rate || (rate == best_rate && tm < best_t)) {
        best = v;
        best_rate = rate;
        best_t = tm;
      }
    }
  }
  return best;
}

void append_authority_map(StudyPlan& plan, const std::filesystem::path& out_dir,
                          const RobustnessDefinition& rob, const RobustnessVariant& best) {
  std::vector<std::pair<std::string, Overrides>> samples;
  const BrakeClass any{"authority", rob.authority_runs, 0.0, 0.0, false};
  for (std::size_t i = 0; i < rob.authority_runs; ++i) {
    std::string scenario;
    Overrides o = robustness_sample(out_dir, rob, "authority", any, i, scenario);
    samples.emplace_back(scenario, std::move(o));
  }
  plan.parts.push_back({kCampaign + "authority", plan.specs.size(), 0, true});
  for (double dead : rob.dead_time_s) {
    for (double lag : rob.lag_s) {
      for (double rate : rob.rate_limit_Nm_per_s) {
        for (std::size_t i = 0; i < samples.size(); ++i) {
          Overrides o = samples[i].second;
          for (const auto& x : best.overrides)
            set_override(o, x.key, x.value);
          set_override(o, rob.dead_time_key, num(dead));
          set_override(o, rob.lag_key, num(lag));
          set_override(o, rob.rate_key, num(rate));
          char idx[32];
          std::snprintf(idx, sizeof idx, "%03zu", i);
          plan.specs.push_back({"robustness/authority/" + num(dead * 1e3) + "ms_" + num(lag * 1e3) +
                                    "ms_" + num(rate) + "/" + idx,
                                samples[i].first,
                                best.controller,
                                std::move(o),
                                {}});
        }
      }
    }
  }
  plan.parts.back().count = plan.specs.size() - plan.parts.back().first;
}

GoalVariants goal_variants(const StudyPlan& plan, const std::vector<nlohmann::json>& metrics,
                           const RobustnessDefinition& rob) {
  const auto variants = robustness_variants(plan.definition, rob);
  struct Score {
    double rate = -1.0;
    double v_loss = 1e300;
  };
  GoalVariants g{variants.front(), variants.front()};
  Score best_new, best_thesis;
  for (const auto& v : variants) {
    std::size_t act = 0, sync = 0;
    std::vector<double> v_loss;
    for (const auto& [cls, rate] : rob.goal_rates) {
      for (const auto& p : plan.parts) {
        if (p.dir != kCampaign + cls + "/" + v.name) continue;
        const Tally t = tally(metrics, p.first, p.count, rob.t_sync_limit_s, &plan, "gravel");
        act += t.activated;
        sync += t.synchronized;
        v_loss.insert(v_loss.end(), t.v_loss.begin(), t.v_loss.end());
      }
    }
    const Score s{act ? static_cast<double>(sync) / static_cast<double>(act) : 0.0,
                  v_loss.empty() ? 1e300 : median(v_loss)};
    const bool is_thesis = is_thesis_controller(plan.definition, v.controller);
    Score& best = is_thesis ? best_thesis : best_new;
    if (s.rate > best.rate || (s.rate == best.rate && s.v_loss < best.v_loss)) {
      best = s;
      (is_thesis ? g.best_thesis : g.best_new) = v;
    }
  }
  return g;
}

void append_goal_check(StudyPlan& plan, const std::filesystem::path& out_dir,
                       const RobustnessDefinition& rob, const GoalVariants& goals) {
  for (const auto& [cls_name, rate] : rob.goal_rates) {
    const BrakeClass* cls = nullptr;
    for (const auto& c : rob.classes)
      if (c.name == cls_name && !c.random) cls = &c;
    if (cls == nullptr) continue;
    // Gravel samples only: draw from the goal stream until goal_runs of them are gravel.
    std::vector<Overrides> samples;
    for (std::size_t i = 0; samples.size() < rob.goal_runs; ++i) {
      std::string scenario;
      Overrides o = robustness_sample(out_dir, rob, "goals/" + cls->name, *cls, i, scenario);
      if (scenario == "gravel") samples.push_back(std::move(o));
    }
    for (const RobustnessVariant* v : {&goals.best_new, &goals.best_thesis}) {
      plan.parts.push_back(
          {kCampaign + "goals/" + cls->name + "/" + v->name, plan.specs.size(), 0, true});
      for (std::size_t i = 0; i < samples.size(); ++i) {
        Overrides o = samples[i];
        for (const auto& x : v->overrides)
          set_override(o, x.key, x.value);
        char idx[32];
        std::snprintf(idx, sizeof idx, "%03zu", i);
        plan.specs.push_back({"robustness/goals/" + cls->name + "/" + v->name + "/" + idx,
                              "gravel",
                              v->controller,
                              std::move(o),
                              {}});
      }
      plan.parts.back().count = plan.specs.size() - plan.parts.back().first;
    }
  }
}

nlohmann::json write_robustness_outputs(const std::filesystem::path& out_dir, const StudyPlan& plan,
                                        const std::vector<nlohmann::json>& metrics,
                                        const RobustnessDefinition& rob,
                                        const RobustnessVariant& best) {
  const auto dir = out_dir / "robustness";
  std::filesystem::create_directories(dir);
  nlohmann::json j;
  j["seed"] = rob.seed;
  j["best_variant"] = best.name;
  j["t_sync_limit_s"] = rob.t_sync_limit_s;
  j["required_rate"] = rob.required_rate;
  j["driver_supervision"] = nlohmann::json::object();
  for (const auto& o : rob.driver_supervision)
    j["driver_supervision"][o.key] = o.value;

  std::ostringstream csv;
  std::ostringstream road_csv;
  std::ostringstream md;
  road_csv << "class,variant,controller,road,runs,activated,synchronized,released,success_rate,"
              "ci_lo,ci_hi,within_limit_rate,median_t_sync_s,median_v_loss_mps,failures\n";
  csv << "class,variant,controller,runs,activated,synchronized,released,success_rate,ci_lo,ci_hi,"
         "resolved_rate,within_limit_rate,median_t_sync_s,median_v_loss_mps,failures\n";
  md << "# Robustness campaign (issue 16)\n\n"
     << "Monte Carlo over roads, entry speed, grade, mass and sensor noise "
     << "(src/difflock/study/robustness.hpp), seed " << rob.seed
     << ". Success: synchronized, among the runs that activated; 95 % Wilson interval. "
     << "Released: ended by supervisor.spin_gone_time_s (the spin-out was gone; not counted as a "
     << "success, but the right ending after a short patch: `resolved` counts synchronized or "
     << "released). "
     << "Within: synchronized within " << num(rob.t_sync_limit_s) << " s. "
     << "Driver supervision (+driver):";
  for (const auto& o : rob.driver_supervision)
    md << " `" << o.key << "=" << o.value << "`";
  md << ".\n";
  const auto variants = robustness_variants(plan.definition, rob);
  std::ostringstream gravel_md;
  for (const auto& cls : rob.classes) {
    md << "\n## Brakes: " << cls.name;
    if (cls.random)
      md << " (dead time 0-50 ms, lag 10-150 ms)";
    else
      md << " (dead time " << num(cls.dead_time_s * 1e3) << " ms, lag " << num(cls.lag_s * 1e3)
         << " ms)";
    md << ", " << cls.runs << " samples per variant\n\n"
       << "| variant | activated | synchronized | success [95 % CI] | released | resolved | "
          "within | median t_sync (s) | median v_loss (m/s) | failures |\n"
          "|---|---|---|---|---|---|---|---|---|---|\n";
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& v : variants) {
      const std::string part_dir = kCampaign + cls.name + "/" + v.name;
      for (const auto& p : plan.parts) {
        if (p.dir != part_dir) continue;
        const Tally t = tally(metrics, p.first, p.count, rob.t_sync_limit_s);
        const double rate =
            t.activated ? static_cast<double>(t.synchronized) / static_cast<double>(t.activated)
                        : std::nan("");
        const Interval ci = wilson_interval(t.synchronized, t.activated);
        const double ts = median(t.t_sync);
        const double vl = median(t.v_loss);
        const double act = static_cast<double>(t.activated);
        const double resolved =
            t.activated ? static_cast<double>(t.synchronized + t.released) / act : std::nan("");
        const double within = t.activated ? static_cast<double>(t.within) / act : std::nan("");
        std::string fails = failures_text(t);
        csv << cls.name << "," << v.name << "," << v.controller << "," << t.runs << ","
            << t.activated << "," << t.synchronized << "," << t.released << ","
            << format_double(rate) << "," << format_double(ci.lo) << "," << format_double(ci.hi)
            << "," << format_double(resolved) << "," << format_double(within) << ","
            << (std::isfinite(ts) ? format_double(ts) : "") << ","
            << (std::isfinite(vl) ? format_double(vl) : "") << ",\"" << fails << "\"\n";
        md << "| " << v.name << " | " << t.activated << " | " << t.synchronized << " | "
           << fixed(rate, 3) << " [" << fixed(ci.lo, 3) << ", " << fixed(ci.hi, 3) << "] | "
           << t.released << " | " << fixed(resolved, 3) << " | " << fixed(within, 3) << " | "
           << fixed(ts, 2) << " | " << fixed(vl, 3) << " | " << fails << " |\n";
        rows.push_back(
            {{"variant", v.name}, {"activated", t.activated}, {"synchronized", t.synchronized}});
        for (const char* road : {"gravel", "split-mu", "patch"}) {
          const Tally r = tally(metrics, p.first, p.count, rob.t_sync_limit_s, &plan, road);
          const double act_r = static_cast<double>(r.activated);
          const Interval ci_r = wilson_interval(r.synchronized, r.activated);
          const double ts_r = median(r.t_sync);
          const double vl_r = median(r.v_loss);
          road_csv << cls.name << "," << v.name << "," << v.controller << "," << road << ","
                   << r.runs << "," << r.activated << "," << r.synchronized << "," << r.released
                   << ","
                   << format_double(r.activated ? static_cast<double>(r.synchronized) / act_r
                                                : std::nan(""))
                   << "," << format_double(ci_r.lo) << "," << format_double(ci_r.hi) << ","
                   << format_double(r.activated ? static_cast<double>(r.within) / act_r
                                                : std::nan(""))
                   << "," << (std::isfinite(ts_r) ? format_double(ts_r) : "") << ","
                   << (std::isfinite(vl_r) ? format_double(vl_r) : "") << ",\"" << failures_text(r)
                   << "\"\n";
          if (std::string(road) == "gravel") {
            gravel_md << "| " << cls.name << " | " << v.name << " | " << r.activated << " | "
                      << r.synchronized << " | "
                      << fixed(r.activated ? static_cast<double>(r.synchronized) / act_r
                                           : std::nan(""),
                               3)
                      << " [" << fixed(ci_r.lo, 3) << ", " << fixed(ci_r.hi, 3) << "] | "
                      << fixed(ts_r, 2) << " | " << fixed(vl_r, 3) << " | " << failures_text(r)
                      << " |\n";
          }
        }
      }
    }
    j["classes"][cls.name] = rows;
  }

  md << "\n## Gravel runs only (issue 16's goals: >= 99 % with the default brakes, >= 95 % "
        "with the slow ones)\n\n"
     << "| brakes | variant | activated | synchronized | success [95 % CI] | median t_sync (s) | "
        "median v_loss (m/s) | failures |\n|---|---|---|---|---|---|---|---|\n"
     << gravel_md.str();

  // Authority map.
  std::ostringstream acsv;
  acsv << "dead_time_s,lag_s,rate_limit_Nm_per_s,runs,activated,within_limit,rate,ci_lo,ci_hi,"
          "meets,meets_with_ci\n";
  md << "\n# Actuator authority map (issue 16 item 5)\n\n"
     << "Variant `" << best.name << "` (the campaign's best in the random-brake class by the "
     << "rate of activated runs synchronized within the limit), " << rob.authority_runs
     << " sampled conditions per cell (the same in every cell). "
     << "A cell meets the requirement when at least " << num(rob.required_rate * 100)
     << " % of its activated runs synchronized within " << num(rob.t_sync_limit_s)
     << " s (`yes`); `yes (CI)` when the Wilson lower bound is above it too.\n";
  const StudyPart* amap = nullptr;
  for (const auto& p : plan.parts)
    if (p.dir == kCampaign + "authority") amap = &p;
  nlohmann::json cells = nlohmann::json::array();
  if (amap != nullptr) {
    std::size_t k = amap->first;
    const std::size_t n = rob.authority_runs;
    for (double rate_limit : rob.rate_limit_Nm_per_s) {
      md << "\n## Rate limit " << num(rate_limit) << " N m/s: rate within "
         << num(rob.t_sync_limit_s) << " s [95 % CI]\n\n| dead time \\ lag |";
      for (double lag : rob.lag_s)
        md << " " << num(lag * 1e3) << " ms |";
      md << "\n|---|";
      for (std::size_t q = 0; q < rob.lag_s.size(); ++q)
        md << "---|";
      md << "\n";
      for (std::size_t a = 0; a < rob.dead_time_s.size(); ++a) {
        md << "| " << num(rob.dead_time_s[a] * 1e3) << " ms |";
        for (std::size_t b = 0; b < rob.lag_s.size(); ++b) {
          // Cells are laid out dead time, lag, rate limit (outer to inner).
          std::size_t r = 0;
          while (rob.rate_limit_Nm_per_s[r] != rate_limit)
            ++r;
          const std::size_t cell = (a * rob.lag_s.size() + b) * rob.rate_limit_Nm_per_s.size() + r;
          const Tally t = tally(metrics, k + cell * n, n, rob.t_sync_limit_s);
          const double rate = t.activated
                                  ? static_cast<double>(t.within) / static_cast<double>(t.activated)
                                  : std::nan("");
          const Interval ci = wilson_interval(t.within, t.activated);
          const bool meets = std::isfinite(rate) && rate >= rob.required_rate;
          const bool meets_ci = ci.lo >= rob.required_rate;
          acsv << format_double(rob.dead_time_s[a]) << "," << format_double(rob.lag_s[b]) << ","
               << format_double(rate_limit) << "," << t.runs << "," << t.activated << ","
               << t.within << "," << format_double(rate) << "," << format_double(ci.lo) << ","
               << format_double(ci.hi) << "," << (meets ? "true" : "false") << ","
               << (meets_ci ? "true" : "false") << "\n";
          md << " " << fixed(rate, 2) << " [" << fixed(ci.lo, 2) << ", " << fixed(ci.hi, 2) << "]"
             << (meets_ci ? " yes (CI)"
                 : meets  ? " yes"
                          : "")
             << " |";
          cells.push_back({{"dead_time_s", rob.dead_time_s[a]},
                           {"lag_s", rob.lag_s[b]},
                           {"rate_limit_Nm_per_s", rate_limit},
                           {"activated", t.activated},
                           {"within_limit", t.within},
                           {"meets", meets}});
        }
        md << "\n";
      }
    }
  }
  j["authority"] = cells;

  // Goal check.
  std::ostringstream gcsv;
  gcsv << "class,variant,controller,role,runs,activated,synchronized,success_rate,ci_lo,ci_hi,"
          "goal_rate,meets,meets_with_ci,median_t_sync_s,median_v_loss_mps,"
          "max_overspeed_mps,failures\n";
  nlohmann::json goal_rows = nlohmann::json::array();
  std::ostringstream goal_md;
  for (const auto& p : plan.parts) {
    const std::string prefix = kCampaign + "goals/";
    if (p.dir.rfind(prefix, 0) != 0 || p.count == 0) continue;
    const std::string rest = p.dir.substr(prefix.size());
    const std::string cls = rest.substr(0, rest.find('/'));
    const std::string variant = rest.substr(rest.find('/') + 1);
    const std::string& controller = plan.specs[p.first].controller;
    const bool is_thesis = is_thesis_controller(plan.definition, controller);
    double goal = std::nan("");
    for (const auto& [c, r] : rob.goal_rates)
      if (c == cls) goal = r;
    const Tally t = tally(metrics, p.first, p.count, rob.t_sync_limit_s);
    const double rate = t.activated
                            ? static_cast<double>(t.synchronized) / static_cast<double>(t.activated)
                            : std::nan("");
    const Interval ci = wilson_interval(t.synchronized, t.activated);
    const bool meets = std::isfinite(rate) && rate >= goal;
    const bool meets_ci = ci.lo >= goal;
    double overspeed = -1e300;
    for (std::size_t k = p.first; k < p.first + p.count; ++k)
      if (is_number(metrics[k], "overspeed_max_mps"))
        overspeed = std::max(overspeed, metrics[k]["overspeed_max_mps"].get<double>());
    const double ts = median(t.t_sync);
    const double vl = median(t.v_loss);
    gcsv << cls << "," << variant << "," << controller << ","
         << (is_thesis ? "best_thesis" : "best_new") << "," << t.runs << "," << t.activated << ","
         << t.synchronized << "," << format_double(rate) << "," << format_double(ci.lo) << ","
         << format_double(ci.hi) << "," << format_double(goal) << "," << (meets ? "true" : "false")
         << "," << (meets_ci ? "true" : "false") << ","
         << (std::isfinite(ts) ? format_double(ts) : "") << ","
         << (std::isfinite(vl) ? format_double(vl) : "") << ","
         << (overspeed > -1e300 ? format_double(overspeed) : "") << ",\"" << failures_text(t)
         << "\"\n";
    goal_md << "| " << cls << " | " << variant << " | " << t.activated << " | " << t.synchronized
            << " | " << fixed(rate, 3) << " [" << fixed(ci.lo, 3) << ", " << fixed(ci.hi, 3)
            << "] | " << fixed(goal, 2) << " | "
            << (meets_ci ? "yes (CI)"
                : meets  ? "yes"
                         : "no")
            << " | " << fixed(ts, 2) << " | " << fixed(vl, 3) << " | " << failures_text(t)
            << " |\n";
    goal_rows.push_back({{"class", cls},
                         {"variant", variant},
                         {"role", is_thesis ? "best_thesis" : "best_new"},
                         {"activated", t.activated},
                         {"synchronized", t.synchronized},
                         {"meets", meets}});
  }
  if (!goal_rows.empty()) {
    md << "\n# Goal check (issue 16's goals, gravel only)\n\n"
       << "The campaign's best variant beyond the thesis and best thesis variant (by their "
       << "success among activated gravel runs of these brake classes), each on " << rob.goal_runs
       << " further gravel samples per class (the same for both). `yes`: the "
       << "rate reaches the goal; `yes (CI)`: its Wilson lower bound does too.\n\n"
       << "| brakes | variant | activated | synchronized | success [95 % CI] | goal | meets | "
          "median t_sync (s) | median v_loss (m/s) | failures |\n"
          "|---|---|---|---|---|---|---|---|---|---|\n"
       << goal_md.str();
  }
  j["goals"] = goal_rows;
  write_file_atomically(dir / "goals.csv", gcsv.str());
  write_file_atomically(dir / "summary.csv", csv.str());
  write_file_atomically(dir / "by_road.csv", road_csv.str());
  write_file_atomically(dir / "authority.csv", acsv.str());
  write_file_atomically(dir / "report.md", md.str());
  return j;
}

}  // namespace difflock::study
