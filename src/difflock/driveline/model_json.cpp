#include "difflock/driveline/model_json.hpp"

#include <initializer_list>

#include "difflock/common/config.hpp"

namespace difflock::driveline {

namespace {

nlohmann::json matrix_rows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      row.push_back(m(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json first_ratio(const Topology& topo, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    if (const auto d = topo.find(n)) return topo.differential(*d).ratio;
  }
  return nullptr;
}

}  // namespace

ModelParams resolve_model_params(const std::vector<std::string>& sets) {
  ConfigDocument doc = parse_config_string("", "<defaults>");
  for (const auto& s : sets)
    apply_override(doc, s);
  const ConfigTable root(doc);
  const ModelParams p = params_from_config(root.table("model"));
  root.finish();
  return p;
}

nlohmann::json model_json(const Topology& topo, const LockSet& locks, const ModelParams& p,
                          const DrivelineModel& m) {
  const double n_total = total_ratios(topo)(0);
  const double j_eqv = p.J_e * n_total * n_total;
  nlohmann::json ratios = nlohmann::json::object();
  for (const auto& d : topo.differentials())
    ratios[d.name] = d.ratio;
  nlohmann::json j;
  j["params"] = {{"J_e", p.J_e},
                 {"J_w", p.J_w},
                 {"N_IA", first_ratio(topo, {"ia"})},
                 {"N_IW", first_ratio(topo, {"iw_front", "iw"})},
                 {"r", p.r}};
  j["B"] = matrix_rows(m.B);
  j["G"] = matrix_rows(m.G);
  j["T"] = matrix_rows(m.T);
  j["B_tilde"] = matrix_rows(m.B_tilde);
  j["G_tilde"] = matrix_rows(m.G_tilde);
  // Extensions (DESIGN.md 6: extend, never rename).
  j["layout"] = topo.name();
  j["locks"] = format_locks(topo, locks);
  j["ratios"] = ratios;
  j["J_e_eqv"] = j_eqv;
  j["k"] = j_eqv / p.J_w;
  j["state_names"] = m.state_names;
  j["T_inv"] = matrix_rows(m.T_inv);
  j["G_tilde_forces"] = matrix_rows(m.G_tilde_forces);
  j["force_transform_exact"] = m.force_transform_exact;
  return j;
}

nlohmann::json model_json(const std::string& layout, const std::string& locks,
                          const std::vector<std::string>& sets) {
  const Topology topo = load_layout(layout);
  const LockSet lock_set = parse_locks(topo, locks);
  const ModelParams p = resolve_model_params(sets);
  return model_json(topo, lock_set, p, derive_model(topo, lock_set, p));
}

}  // namespace difflock::driveline
