#pragma once
// Robustness campaign and actuator authority map of the study (issue 16 items 4 and 5).
//
// Campaign: a Monte Carlo over the conditions a truck meets, for every registered
// controller (sim::controller_names(), so a controller added there joins by itself):
//  - roads: gravel with fresh seeds; split-µ with the low side ice or snow and the high
//    side wet or dry asphalt, on either side (mirrored); short low-µ patches of 5, 10 or
//    20 m on either side followed by dry road (friction maps written by
//    write_robustness_roads, the dry tire shape with the map's µ);
//  - entry speed 10..60 km/h in the gear nearest 1500 rpm, grade 0..10 % (at most 5 % at
//    60 km/h, linear from 40 km/h, so the engine can hold the entry speed), mass 20..30 t,
//    sensor noise 0.5..2 x the default, a sensor seed per run;
//  - brakes in three classes: "default" (the truck's 10 ms dead time + 30 ms lag), "slow"
//    (30 ms + 60 ms, the case of issue 16) and "random" (dead time 0..50 ms, lag
//    10..150 ms, uniform).
// Sample i of a class is the same for every controller variant (paired comparison); it
// is drawn from a SplitMix64 stream of (seed, class, i) alone, so the plan, and therefore
// every output, is independent of the thread count.
// Variants per controller: "<c>" (the study's tuning: the rescaled grid's centre, library
// defaults) and "<c>+driver" (with the driver supervision of supervisor.*); the thesis
// controllers also "<c>:thesis" and "<c>:thesis+driver" (the printed grid's centre and
// the reproduction profile, StudyDefinition::reproduction_overrides); the controllers
// beyond the thesis also one variant per estimator option of issue 16 item 2
// (RobustnessDefinition::estimator_variants: "<c>+est" the force-rate states,
// "<c>+est_brakes" the brakes through the nominal actuator), so the campaign measures
// what the lower-lag estimator does in the loop.
// A run succeeds when it synchronized; rates are over the runs that activated, with a
// 95 % Wilson score interval. spin_gone endings (released, not a failure of the truck)
// are counted apart and are not successes.
//
// Authority map: for the variant with the highest rate of activated runs synchronized within
// t_sync_limit_s in the random class (ties: lower median t_sync), a grid of brake dead time x lag x
// rate limit with the same sampled conditions in every cell; a cell meets the requirement when at
// least `required_rate` of its activated runs synchronized within `t_sync_limit_s`.
//
// Layout under the study directory:
//   robustness/roads/patch_<side>_<length>m.csv   the friction maps of the short patches
//   robustness/<class>/<variant>/runs.csv|pareto.csv
//   robustness/authority/runs.csv|pareto.csv      all cells, brake keys as columns
//   robustness/summary.csv                        per class and variant (below)
//   robustness/by_road.csv                        the same per class, variant and road
//                                                 (gravel, split-mu, patch: issue 16's
//                                                 goals are stated on gravel)
//   robustness/authority.csv                      per cell
//   robustness/goals/<class>/<variant>/runs.csv   the goal check's runs (gravel only)
//   robustness/goals.csv                          the goal check per class and variant
//   robustness/report.md                          all tables
// and "robustness" in study.json (definitions, the best variant, wall times).

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/study/study.hpp"

namespace difflock::study {

/// 95 % Wilson score interval of k successes in n trials ([0, 1] for n = 0).
struct Interval {
  double lo = 0.0;
  double hi = 1.0;
};
Interval wilson_interval(std::size_t k, std::size_t n, double z = 1.959963984540054);

struct BrakeClass {
  std::string name;          ///< "default", "slow", "random"
  std::size_t runs = 0;      ///< samples per variant
  double dead_time_s = 0.0;  ///< fixed values (random: ignored)
  double lag_s = 0.0;
  bool random = false;  ///< dead time U[0, 50 ms], lag U[10, 150 ms]
};

struct RobustnessDefinition {
  std::uint64_t seed = 16;  ///< issue 16
  std::vector<BrakeClass> classes{{"default", 40, 0.01, 0.03, false},
                                  {"slow", 40, 0.03, 0.06, false},
                                  {"random", 100, 0.0, 0.0, true}};
  /// The driver supervision profile (supervisor.* departures, tuning_types.hpp).
  Overrides driver_supervision{{"supervisor.spin_gone_time_s", "1"},
                               {"supervisor.driver_speed_bound_mps", "0.5"},
                               {"supervisor.window_entry_faults", "true"}};
  /// Estimator options (estimation/tire_force_kf.hpp), each a campaign variant of every
  /// controller beyond the thesis: suffix and overrides.
  std::vector<std::pair<std::string, Overrides>> estimator_variants{
      {"+est", {{"estimator.force_model", "integrated_random_walk"}}},
      {"+est_brakes", {{"estimator.brake_input", "actuator_model"}}}};
  std::vector<double> patch_lengths_m{5.0, 10.0, 20.0};
  // Authority map.
  std::vector<double> dead_time_s{0.0, 0.01, 0.02, 0.03, 0.04, 0.05};
  std::vector<double> lag_s{0.01, 0.03, 0.06, 0.1, 0.15};
  std::vector<double> rate_limit_Nm_per_s{2e4, 5e4, 2e5};
  std::size_t authority_runs = 30;  ///< samples per cell
  double t_sync_limit_s = 2.0;
  double required_rate = 0.95;
  // Goal check (issue 16's goals are stated on gravel, where the campaign has only about a
  // dozen activated runs per class and variant: too few for a Wilson bound to say anything
  // about 95 %): the best new and the best thesis variant, by the campaign's gravel runs,
  // each on `goal_runs` further gravel samples of every fixed-brake class with a goal.
  std::size_t goal_runs = 150;
  /// Issue 16's required success rate per brake class (default 99 %, 30 + 60 ms 95 %).
  std::vector<std::pair<std::string, double>> goal_rates{{"default", 0.99}, {"slow", 0.95}};
  std::string dead_time_key = "truck.brake_dead_time_s";
  std::string lag_key = "truck.brake_lag_s";
  std::string rate_key = "truck.brake_rate_limit_Nm_per_s";
};

struct RobustnessVariant {
  std::string name;        ///< "smc", "smc+driver", "smc:thesis", "smc:thesis+driver", "alloc+est"
  std::string controller;  ///< value of --controller
  Overrides overrides;     ///< tuning and profile
};

/// The variants of every registered controller (`thesis` names the thesis controllers).
std::vector<RobustnessVariant> robustness_variants(const StudyDefinition& def,
                                                   const RobustnessDefinition& rob);

/// Writes the short-patch friction maps under `out_dir`/robustness/roads (design time:
/// before the runs that read them).
void write_robustness_roads(const std::filesystem::path& out_dir, const RobustnessDefinition& rob);

/// Overrides of sample `i` of a class (road, speed and gear, grade, mass, noise, brakes).
/// `stream` separates the campaign ("campaign/<class>") from the authority map.
Overrides robustness_sample(const std::filesystem::path& out_dir, const RobustnessDefinition& rob,
                            const std::string& stream, const BrakeClass& brakes, std::size_t i,
                            std::string& scenario);

/// Appends the campaign's parts (robustness/<class>/<variant>) to `plan`.
void append_robustness_campaign(StudyPlan& plan, const std::filesystem::path& out_dir,
                                const RobustnessDefinition& rob);

/// The campaign's best variant from the metrics of `plan` (index-aligned), see above.
RobustnessVariant best_variant(const StudyPlan& plan, const std::vector<nlohmann::json>& metrics,
                               const RobustnessDefinition& rob);

/// Appends the authority map's part (robustness/authority) for `best` to `plan`.
void append_authority_map(StudyPlan& plan, const std::filesystem::path& out_dir,
                          const RobustnessDefinition& rob, const RobustnessVariant& best);

/// The goal check's two variants: the best beyond the thesis and the best thesis one, each by
/// its campaign success rate among activated gravel runs of the goal classes pooled (ties:
/// lower median v_loss).
struct GoalVariants {
  RobustnessVariant best_new;
  RobustnessVariant best_thesis;
};
GoalVariants goal_variants(const StudyPlan& plan, const std::vector<nlohmann::json>& metrics,
                           const RobustnessDefinition& rob);

/// Appends the goal check's parts (robustness/goals/<class>/<variant>) to `plan`: gravel
/// samples only, the same for both variants, drawn from their own stream.
void append_goal_check(StudyPlan& plan, const std::filesystem::path& out_dir,
                       const RobustnessDefinition& rob, const GoalVariants& goals);

/// Writes summary.csv, authority.csv and report.md under `out_dir`/robustness from the
/// campaign's and the map's parts of `plan`; returns the "robustness" entry of study.json.
nlohmann::json write_robustness_outputs(const std::filesystem::path& out_dir, const StudyPlan& plan,
                                        const std::vector<nlohmann::json>& metrics,
                                        const RobustnessDefinition& rob,
                                        const RobustnessVariant& best);

}  // namespace difflock::study
