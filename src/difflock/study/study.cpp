#include "difflock/study/study.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "difflock/common/config.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/driveline/analysis.hpp"
#include "difflock/driveline/topology.hpp"
#include "difflock/plant/truck_params.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/study/bandwidth.hpp"
#include "difflock/study/grid.hpp"

namespace difflock::study {
namespace {

std::string index3(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%03zu", i);
  return buf;
}

Overrides representative(const std::string& controller, std::size_t index) {
  const auto tunings = expand_grid(builtin_grid("thesis_" + controller));
  if (index >= tunings.size()) {
    throw std::invalid_argument("representative tuning index " + std::to_string(index) +
                                " outside the " + controller + " grid");
  }
  return tunings[index];
}

const char* grid_kind_name(GridKind k) {
  switch (k) {
    case GridKind::printed:
      return "printed";
    case GridKind::bandwidth:
      return "bandwidth";
    case GridKind::rescaled:
      return "rescaled";
  }
  return "printed";
}

}  // namespace

Grid study_grid(GridKind kind, const std::string& controller) {
  switch (kind) {
    case GridKind::printed:
      return builtin_grid("printed_" + controller);
    case GridKind::bandwidth:
      return bandwidth_grid(controller, builtin_nominal_loop());
    case GridKind::rescaled:
      return builtin_grid("thesis_" + controller);
  }
  return builtin_grid("thesis_" + controller);
}

void set_override(Overrides& o, const std::string& key, const std::string& value) {
  for (auto& x : o) {
    if (x.key == key) {
      x.value = value;
      return;
    }
  }
  o.push_back({key, value});
}

StudyPlan make_study_plan(const std::filesystem::path& out_dir, const StudyDefinition& def) {
  StudyPlan plan;
  plan.definition = def;
  auto begin_part = [&](std::string dir, bool sweep) {
    plan.parts.push_back({std::move(dir), plan.specs.size(), 0, sweep});
  };
  auto end_part = [&] { plan.parts.back().count = plan.specs.size() - plan.parts.back().first; };

  for (const auto& road : def.roads) {
    for (const auto& c : def.controllers) {
      begin_part("sweeps/" + road.name + "/" + c, true);
      const auto tunings = expand_grid(builtin_grid("thesis_" + c));
      for (std::size_t i = 0; i < tunings.size(); ++i) {
        plan.specs.push_back(
            {road.name + "/" + c + "/" + index3(i), road.scenario, c, tunings[i], {}});
      }
      end_part();
    }
  }
  for (const auto& road : def.roads) {
    const auto tunings = expand_grid(builtin_grid("thesis_" + def.engine_mode_controller));
    for (const auto& mode : def.engine_modes) {
      begin_part("engine_modes/" + road.name + "/" + mode.name, true);
      for (std::size_t i = 0; i < tunings.size(); ++i) {
        Overrides o = tunings[i];
        o.push_back({def.engine_mode_key, mode.value});
        plan.specs.push_back(
            {road.name + "/" + def.engine_mode_controller + "_" + mode.name + "/" + index3(i),
             road.scenario,
             def.engine_mode_controller,
             std::move(o),
             {}});
      }
      end_part();
    }
  }
  // The reproduction profile: sweeps and engine modes with the thesis's options.
  auto profile = [&](const Overrides& tuning, const Overrides& changes) {
    Overrides o = tuning;
    for (const auto& x : def.reproduction_overrides)
      set_override(o, x.key, x.value);
    for (const auto& x : changes)
      set_override(o, x.key, x.value);
    return o;
  };
  auto add_sweep = [&](const std::string& dir, const std::string& label, const StudyRoad& road,
                       const std::string& c, const std::vector<Overrides>& tunings,
                       const Overrides& changes) {
    begin_part(dir, true);
    for (std::size_t i = 0; i < tunings.size(); ++i) {
      plan.specs.push_back(
          {label + "/" + index3(i), road.scenario, c, profile(tunings[i], changes), {}});
    }
    end_part();
  };
  for (const auto& rep : def.reproductions) {
    const std::string root = "reproduction/" + rep.name;
    for (const auto& road : def.roads) {
      for (const auto& c : def.controllers) {
        add_sweep(root + "/sweeps/" + road.name + "/" + c, rep.name + "/" + road.name + "/" + c,
                  road, c, expand_grid(study_grid(rep.grid, c)), {});
      }
    }
    for (const auto& road : def.roads) {
      const auto tunings = expand_grid(study_grid(rep.grid, def.engine_mode_controller));
      for (const auto& mode : def.engine_modes) {
        add_sweep(root + "/engine_modes/" + road.name + "/" + mode.name,
                  rep.name + "/" + road.name + "/" + def.engine_mode_controller + "_" + mode.name,
                  road, def.engine_mode_controller, tunings, {{def.engine_mode_key, mode.value}});
      }
    }
  }
  for (const auto& d : def.departures) {
    for (const auto& road : def.roads) {
      const std::string root = "departures/" + d.name + "/" + road.name + "/";
      if (d.controllers.empty()) {
        Overrides changes{{def.engine_mode_key, d.engine_mode}};
        changes.insert(changes.end(), d.set.begin(), d.set.end());
        add_sweep(root + d.engine_mode, d.name + "/" + road.name + "/" + d.engine_mode, road,
                  def.engine_mode_controller,
                  expand_grid(study_grid(d.grid, def.engine_mode_controller)), changes);
      }
      for (const auto& c : d.controllers) {
        add_sweep(root + c, d.name + "/" + road.name + "/" + c, road, c,
                  expand_grid(study_grid(d.grid, c)), d.set);
      }
    }
  }
  for (const auto& road : def.roads) {
    for (const auto& c : def.controllers) {
      const std::string dir = "representative/" + road.name + "/" + c;
      begin_part(dir, false);
      plan.specs.push_back({road.name + "/" + c + "/representative", road.scenario, c,
                            representative(c, def.representative_tuning), out_dir / dir});
      end_part();
    }
  }
  {
    const auto road = std::find_if(def.roads.begin(), def.roads.end(), [&](const StudyRoad& r) {
      return r.name == def.estimator_road;
    });
    if (road == def.roads.end()) throw std::invalid_argument("estimator road is not a study road");
    begin_part("estimator", false);
    plan.specs.push_back({road->name + "/" + def.estimator_controller + "/estimator",
                          road->scenario, def.estimator_controller,
                          representative(def.estimator_controller, def.representative_tuning),
                          out_dir / "estimator"});
    end_part();
  }
  const auto brake = expand_grid(builtin_grid(def.brake_grid));
  const auto rep = representative(def.brake_controller, def.representative_tuning);
  for (const auto& road : def.roads) {
    begin_part("brake_actuator/" + road.name, true);
    for (std::size_t i = 0; i < brake.size(); ++i) {
      Overrides o = rep;
      o.insert(o.end(), brake[i].begin(), brake[i].end());
      plan.specs.push_back({road.name + "/" + def.brake_controller + "_brake/" + index3(i),
                            road.scenario,
                            def.brake_controller,
                            std::move(o),
                            {}});
    }
    end_part();
  }
  return plan;
}

void write_study_outputs(const std::filesystem::path& out_dir, const StudyPlan& plan,
                         const std::vector<nlohmann::json>& metrics, const nlohmann::json& coupling,
                         const nlohmann::json& manifest) {
  if (metrics.size() != plan.specs.size()) {
    throw std::invalid_argument("write_study_outputs: one metrics object per run is needed");
  }
  std::size_t failed = 0;
  for (const auto& m : metrics) {
    const auto it = m.find("synchronized");
    if (it == m.end() || !it->is_boolean() || !it->get<bool>()) ++failed;
  }
  // Files the study itself wrote (the campaign's road maps) are passed to the runs by their
  // path in `out_dir`, which is a staging directory renamed at the end; runs.csv records them
  // relative to the study directory, so it names files that exist and is the same whichever
  // directory (or machine) the study was written in.
  const std::string prefix = (out_dir / "").string();
  for (const auto& part : plan.parts) {
    std::vector<RunSpec> specs(
        plan.specs.begin() + static_cast<std::ptrdiff_t>(part.first),
        plan.specs.begin() + static_cast<std::ptrdiff_t>(part.first + part.count));
    for (auto& s : specs) {
      if (s.scenario.starts_with(prefix)) s.scenario.erase(0, prefix.size());
      for (auto& o : s.overrides) {
        if (o.value.starts_with(prefix)) o.value.erase(0, prefix.size());
      }
    }
    const std::vector<nlohmann::json> m(
        metrics.begin() + static_cast<std::ptrdiff_t>(part.first),
        metrics.begin() + static_cast<std::ptrdiff_t>(part.first + part.count));
    const auto dir = out_dir / part.dir;
    std::filesystem::create_directories(dir);
    if (part.sweep) {
      write_file_atomically(dir / "runs.csv", format_runs_csv(specs, m));
      write_file_atomically(dir / "pareto.csv", format_pareto_csv(specs, m));
    } else if (!std::filesystem::exists(dir / "metrics.json")) {
      // The RunFunction writes metrics.json beside the trace; make sure it is there.
      write_file_atomically(dir / "metrics.json", m.front().dump(2) + "\n");
    }
  }
  if (coupling.is_object())
    write_file_atomically(out_dir / "coupling.json", coupling.dump(2) + "\n");
  nlohmann::json study = manifest.is_object() ? manifest : nlohmann::json::object();
  study["runs"] = plan.specs.size();
  study["failed_runs"] = failed;
  study["roads"] = nlohmann::json::array();
  for (const auto& r : plan.definition.roads)
    study["roads"].push_back({{"name", r.name}, {"scenario", r.scenario}});
  study["controllers"] = plan.definition.controllers;
  study["engine_modes"] = nlohmann::json::array();
  for (const auto& m : plan.definition.engine_modes)
    study["engine_modes"].push_back(m.name);
  study["representative_tuning"] = plan.definition.representative_tuning;
  study["brake_actuator"] = {{"lag_key", plan.definition.lag_key},
                             {"dead_time_key", plan.definition.dead_time_key},
                             {"controller", plan.definition.brake_controller}};
  // What the report needs to print the reproduction: its overrides, each grid's span of
  // nominal bandwidth (bandwidth.hpp), and the departures with the directories to compare.
  const NominalLoop loop = builtin_nominal_loop();
  const auto& def = plan.definition;
  nlohmann::json repro;
  repro["overrides"] = nlohmann::json::object();
  for (const auto& o : def.reproduction_overrides)
    repro["overrides"][o.key] = o.value;
  const BandwidthSpan rule = rule_span(loop);
  repro["bandwidth_rule"] = {{"lo_radps", rule.lo_radps},
                             {"hi_radps", rule.hi_radps},
                             {"b_per_Nm_s2", loop.b_per_Nm_s2},
                             {"Ts_s", loop.Ts_s},
                             {"delay_s", loop.delay_s}};
  repro["grids"] = nlohmann::json::array();
  for (GridKind k : {GridKind::printed, GridKind::bandwidth, GridKind::rescaled}) {
    for (const auto& c : def.controllers) {
      const Grid g = study_grid(k, c);
      const BandwidthSpan span = grid_bandwidth_span(g, c, loop);
      nlohmann::json axes = nlohmann::json::object();
      for (const auto& a : g.axes)
        axes[a.key] = a.values;
      nlohmann::json fixed = nlohmann::json::object();
      for (const auto& [key, v] : g.fixed)
        fixed[key] = v;
      repro["grids"].push_back({{"grid", grid_kind_name(k)},
                                {"controller", c},
                                {"source", g.source},
                                {"bandwidth_lo_radps", span.lo_radps},
                                {"bandwidth_hi_radps", span.hi_radps},
                                {"axes", axes},
                                {"fixed", fixed}});
    }
  }
  repro["variants"] = nlohmann::json::array();
  for (const auto& r : def.reproductions)
    repro["variants"].push_back({{"name", r.name}, {"grid", grid_kind_name(r.grid)}});
  study["reproduction"] = repro;
  study["departures"] = nlohmann::json::array();
  for (const auto& d : def.departures) {
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& road : def.roads) {
      if (d.controllers.empty()) {
        pairs.push_back(
            {{"road", road.name},
             {"controller", def.engine_mode_controller + " " + d.engine_mode},
             {"without", "reproduction/printed/engine_modes/" + road.name + "/" + d.engine_mode},
             {"with", "departures/" + d.name + "/" + road.name + "/" + d.engine_mode}});
      }
      for (const auto& c : d.controllers) {
        pairs.push_back({{"road", road.name},
                         {"controller", c},
                         {"without", "reproduction/printed/sweeps/" + road.name + "/" + c},
                         {"with", "departures/" + d.name + "/" + road.name + "/" + c}});
      }
    }
    study["departures"].push_back({{"name", d.name},
                                   {"option", d.option},
                                   {"thesis", d.thesis},
                                   {"extension", d.extension},
                                   {"description", d.description},
                                   {"pairs", pairs}});
  }
  study["parts"] = nlohmann::json::array();
  for (const auto& p : plan.parts)
    study["parts"].push_back({{"dir", p.dir}, {"runs", p.count}});
  write_file_atomically(out_dir / "study.json", study.dump(2) + "\n");
}

// Fig. 2.10 data (the `difflock analyze coupling --format json` schema) with the k of each
// study road marked: k = J_crank i_g^2 (N_IA N_IW)^2 / J_w for the scenario's gear.
nlohmann::json coupling_data(const StudyDefinition& def) {
  constexpr double kMin = 1e-2;
  constexpr double kMax = 1e2;
  constexpr int kPoints = 201;
  const auto curves = driveline::coupling_curves(driveline::builtin_layout("6x4"),
                                                 driveline::log_grid(kMin, kMax, kPoints));
  nlohmann::json j;
  for (const char* key : {"k", "open_ratio", "locked_beta_ratio", "locked_delta_ratio"}) {
    j[key] = nlohmann::json::array();
  }
  for (const auto& c : curves) {
    j["k"].push_back(c.k);
    j["open_ratio"].push_back(c.open_ratio);
    j["locked_beta_ratio"].push_back(c.locked_beta_ratio);
    j["locked_delta_ratio"].push_back(c.locked_delta_ratio);
  }
  const plant::TruckParams truck;  // the built-in truck (configs/truck.toml)
  j["markers"] = nlohmann::json::object();
  for (const auto& road : def.roads) {
    const ConfigDocument doc = sim::load_scenario(road.scenario);
    const long long gear =
        ConfigTable(doc).table("scenario").integer("gear", 9, 1, truck.gear_count());
    const double ig = truck.gear_ratios[static_cast<std::size_t>(gear - 1)];
    const double n = truck.ia_ratio * truck.iw_ratio;
    j["markers"][road.name + " (gear " + std::to_string(gear) + ")"] =
        truck.engine_inertia_kgm2 * ig * ig * n * n / truck.wheel_inertia_kgm2;
  }
  return j;
}

}  // namespace difflock::study
