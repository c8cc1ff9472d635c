#include "difflock/study/whole_study.hpp"

#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace difflock::study {

WholeStudy::WholeStudy(const std::filesystem::path& out_dir, StudyDefinition def,
                       RobustnessDefinition rob)
    : out_dir_(out_dir), def_(std::move(def)), rob_(std::move(rob)) {
  plan_ = make_study_plan(out_dir_, def_);
  write_robustness_roads(out_dir_, rob_);
  append_robustness_campaign(plan_, out_dir_, rob_);
}

std::span<const RunSpec> WholeStudy::pending() const noexcept {
  if (done()) return {};
  return std::span<const RunSpec>(plan_.specs).subspan(stage_first_);
}

void WholeStudy::submit(std::vector<nlohmann::json> metrics, double wall_s) {
  if (done()) throw std::invalid_argument("WholeStudy::submit: every stage is already submitted");
  const std::size_t expected = plan_.specs.size() - stage_first_;
  if (metrics.size() != expected) {
    throw std::invalid_argument("WholeStudy::submit: stage " + std::to_string(stage_ + 1) +
                                " has " + std::to_string(expected) + " runs but " +
                                std::to_string(metrics.size()) + " results were given");
  }
  for (auto& m : metrics)
    metrics_.push_back(std::move(m));
  stage_wall_s_.push_back(wall_s);
  ++stage_;
  stage_first_ = plan_.specs.size();
  if (stage_ == 1) {
    // The authority map is for the campaign's best variant: its plan needs stage 1.
    best_ = best_variant(plan_, metrics_, rob_);
    append_authority_map(plan_, out_dir_, rob_, best_);
    append_goal_check(plan_, out_dir_, rob_, goal_variants(plan_, metrics_, rob_));
  }
}

double WholeStudy::wall_s() const noexcept {
  return std::accumulate(stage_wall_s_.begin(), stage_wall_s_.end(), 0.0);
}

void WholeStudy::write_outputs(nlohmann::json manifest) const {
  if (!done()) {
    throw std::invalid_argument("WholeStudy::write_outputs: stage " + std::to_string(stage_ + 1) +
                                " of " + std::to_string(kStages) + " has no results yet");
  }
  const double wall = wall_s();
  manifest["simulation_wall_s"] = wall;
  manifest["runs_per_s"] = wall > 0 ? static_cast<double>(plan_.specs.size()) / wall : 0.0;
  manifest["robustness"] = write_robustness_outputs(out_dir_, plan_, metrics_, rob_, best_);
  manifest["robustness"]["authority_wall_s"] = stage_wall_s_.back();
  write_study_outputs(out_dir_, plan_, metrics_, coupling_data(def_), manifest);
}

}  // namespace difflock::study
