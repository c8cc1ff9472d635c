#include "difflock/study/sweep.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "difflock/common/error.hpp"
#include "difflock/study/pareto.hpp"
#include "difflock/study/thread_pool.hpp"

namespace difflock::study {
namespace {

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string cell(const nlohmann::json& v) {
  switch (v.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return "";
    case nlohmann::json::value_t::boolean:
      return v.get<bool>() ? "true" : "false";
    case nlohmann::json::value_t::number_integer:
      return std::to_string(v.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return std::to_string(v.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return format_double(v.get<double>());
    case nlohmann::json::value_t::string:
      return csv_quote(v.get<std::string>());
    default:
      return csv_quote(v.dump());
  }
}

// Flattens nested objects into dotted keys: {"lock_times_s": {"ia": 1}} -> lock_times_s.ia.
void flatten(const nlohmann::json& obj, const std::string& prefix,
             std::map<std::string, const nlohmann::json*>& out) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) {
      flatten(*it, key, out);
    } else {
      out[key] = &*it;
    }
  }
}

std::optional<double> number_at(const nlohmann::json& m, const std::string& key) {
  const auto it = m.find(key);
  if (it == m.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

bool synchronized(const nlohmann::json& m) {
  const auto it = m.find("synchronized");
  return it != m.end() && it->is_boolean() && it->get<bool>();
}

}  // namespace

const std::vector<std::string>& metric_columns() {
  static const std::vector<std::string> cols{"synchronized",
                                             "failure",
                                             "t_start_s",
                                             "t_end_s",
                                             "t_sync_s",
                                             "v_loss_mps",
                                             "jerk_rms_mps3",
                                             "brake_impulse_Nms",
                                             "engine_impulse_Nms",
                                             "lock_times_s.ia",
                                             "lock_times_s.iw_front",
                                             "lock_times_s.iw_rear",
                                             "shock_energy_J",
                                             "peak_yaw_moment_Nm",
                                             "peak_brake_torque_Nm",
                                             "peak_brake_request_Nm",
                                             "overspeed_max_mps",
                                             "abort_reason"};
  return cols;
}

nlohmann::json failed_run_metrics(const std::string& what) {
  return nlohmann::json{{"synchronized", false}, {"failure", "error: " + what}};
}

SweepResult run_sweep(const std::vector<RunSpec>& specs, const RunFunction& run,
                      const SweepOptions& options) {
  SweepResult result;
  result.metrics.assign(specs.size(), nlohmann::json());
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  ParallelOptions popt;
  popt.jobs = options.jobs;
  popt.cancel = options.cancel;
  popt.progress_interval = options.progress_interval;
  if (options.progress) {
    popt.progress = [&](std::size_t done) { options.progress({done, specs.size(), elapsed()}); };
  }
  result.completed = parallel_for_indexed(
      specs.size(),
      [&](std::size_t i) {
        try {
          result.metrics[i] = run(specs[i]);
        } catch (const InputError&) {
          throw;  // bad input stops the whole sweep: every run would fail the same way
        } catch (const std::exception& e) {
          result.metrics[i] = failed_run_metrics(e.what());
        }
      },
      popt);
  result.cancelled = result.completed < specs.size();
  result.wall_s = elapsed();
  return result;
}

std::string format_runs_csv(const std::vector<RunSpec>& specs,
                            const std::vector<nlohmann::json>& metrics, std::size_t count) {
  count = std::min({count, specs.size(), metrics.size()});
  std::vector<std::string> param_cols;
  for (std::size_t i = 0; i < count; ++i) {
    for (const auto& o : specs[i].overrides) {
      if (std::find(param_cols.begin(), param_cols.end(), o.key) == param_cols.end()) {
        param_cols.push_back(o.key);
      }
    }
  }
  std::vector<std::map<std::string, const nlohmann::json*>> flat(count);
  std::set<std::string> extra;
  const auto& known = metric_columns();
  for (std::size_t i = 0; i < count; ++i) {
    if (metrics[i].is_object()) flatten(metrics[i], "", flat[i]);
    for (const auto& [k, v] : flat[i]) {
      if (std::find(known.begin(), known.end(), k) == known.end()) extra.insert(k);
    }
  }
  std::string out = "run,label,scenario,controller";
  for (const auto& c : param_cols)
    out += "," + csv_quote(c);
  for (const auto& c : known)
    out += "," + c;
  for (const auto& c : extra)
    out += "," + csv_quote(c);
  out += "\n";
  for (std::size_t i = 0; i < count; ++i) {
    const auto& s = specs[i];
    out += std::to_string(i) + "," + csv_quote(s.label) + "," + csv_quote(s.scenario) + "," +
           csv_quote(s.controller);
    for (const auto& c : param_cols) {
      out += ",";
      // The last override of a key wins, as with repeated --set.
      for (auto it = s.overrides.rbegin(); it != s.overrides.rend(); ++it) {
        if (it->key == c) {
          out += csv_quote(it->value);
          break;
        }
      }
    }
    auto put = [&](const std::string& c) {
      out += ",";
      const auto it = flat[i].find(c);
      if (it != flat[i].end()) out += cell(*it->second);
    };
    for (const auto& c : known)
      put(c);
    for (const auto& c : extra)
      put(c);
    out += "\n";
  }
  return out;
}

const std::vector<MetricPair>& thesis_metric_pairs() {
  static const std::vector<MetricPair> pairs{{"t_sync_s", "v_loss_mps"},
                                             {"t_sync_s", "jerk_rms_mps3"},
                                             {"t_sync_s", "brake_impulse_Nms"},
                                             {"t_sync_s", "engine_impulse_Nms"},
                                             {"brake_impulse_Nms", "engine_impulse_Nms"}};
  return pairs;
}

std::string format_pareto_csv(const std::vector<RunSpec>& specs,
                              const std::vector<nlohmann::json>& metrics,
                              const std::vector<MetricPair>& pairs) {
  const std::size_t n = std::min(specs.size(), metrics.size());
  std::string out = "x_metric,y_metric,rank,run,label,x,y\n";
  for (const auto& p : pairs) {
    std::vector<double> x(n, 0.0);
    std::vector<double> y(n, 0.0);
    std::vector<bool> ok(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      const auto xv = number_at(metrics[i], p.x);
      const auto yv = number_at(metrics[i], p.y);
      ok[i] = synchronized(metrics[i]) && xv && yv;
      if (ok[i]) {
        x[i] = *xv;
        y[i] = *yv;
      }
    }
    const auto front = pareto_front_2d(x, y, ok);
    for (std::size_t r = 0; r < front.size(); ++r) {
      const std::size_t i = front[r];
      out += p.x + "," + p.y + "," + std::to_string(r) + "," + std::to_string(i) + "," +
             csv_quote(specs[i].label) + "," + format_double(x[i]) + "," + format_double(y[i]) +
             "\n";
    }
  }
  return out;
}

}  // namespace difflock::study
