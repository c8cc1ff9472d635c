#pragma once
// The whole `difflock study` as a sequence of stages of runs (issues 6, 16 and 17).
//
// Stage 1 is the thesis study (make_study_plan) together with the robustness campaign
// (append_robustness_campaign); stage 2 is the actuator authority map and the goal check,
// which are for the campaign's best variants and so can only be planned once stage 1's
// results are in (best_variant, append_authority_map, goal_variants, append_goal_check). Whoever
// runs the specs (the CLI's thread pool, the Python package's pool, Dask workers) drives the same
// object, so every way in writes the same study directory, byte for byte apart from the timing
// entries of study.json:
//
//     WholeStudy s(staging_dir);
//     while (!s.done()) s.submit(run_all(s.pending()), wall_s);
//     s.write_outputs({{"difflock_version", ...}, {"jobs", n}});
//
// Design time only: it allocates and throws (std::invalid_argument for a protocol error:
// results of the wrong count, a submit after the last stage, outputs before it).

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "difflock/study/robustness.hpp"
#include "difflock/study/study.hpp"

namespace difflock::study {

class WholeStudy {
 public:
  /// Plans stage 1 into `out_dir` (trace directories and the campaign's road files are
  /// under it; write_robustness_roads runs here, so `out_dir` must exist and be writable).
  explicit WholeStudy(const std::filesystem::path& out_dir, StudyDefinition def = {},
                      RobustnessDefinition rob = {});

  /// Number of stages (2: the study with the campaign, then the authority map).
  static constexpr std::size_t kStages = 2;

  /// True once every stage's results are submitted.
  bool done() const noexcept { return stage_ == kStages; }
  /// 0-based index of the stage pending() lists (kStages when done).
  std::size_t stage() const noexcept { return stage_; }
  /// The runs of the current stage, in plan order (empty when done).
  std::span<const RunSpec> pending() const noexcept;

  /// Takes the current stage's metrics (index-aligned with pending()) and the wall time it
  /// took, then plans the next stage. Throws std::invalid_argument on a count mismatch or
  /// when done().
  void submit(std::vector<nlohmann::json> metrics, double wall_s);

  /// Writes robustness/ and every study file into the directory given to the constructor.
  /// `manifest` entries (version, jobs) are merged into study.json;
  /// simulation_wall_s, runs_per_s and robustness.authority_wall_s come from the stages'
  /// wall times. Throws std::invalid_argument unless done().
  void write_outputs(nlohmann::json manifest) const;

  const StudyPlan& plan() const noexcept { return plan_; }
  /// Every submitted metric, index-aligned with plan().specs.
  const std::vector<nlohmann::json>& metrics() const noexcept { return metrics_; }
  /// The campaign's best variant (valid after stage 1).
  const RobustnessVariant& best() const noexcept { return best_; }
  /// Sum of the stages' wall times, s.
  double wall_s() const noexcept;

 private:
  std::filesystem::path out_dir_;
  StudyDefinition def_;
  RobustnessDefinition rob_;
  StudyPlan plan_;
  std::vector<nlohmann::json> metrics_;
  std::vector<double> stage_wall_s_;
  std::size_t stage_ = 0;
  std::size_t stage_first_ = 0;  ///< index in plan_.specs of pending()'s first run
  RobustnessVariant best_;
};

}  // namespace difflock::study
