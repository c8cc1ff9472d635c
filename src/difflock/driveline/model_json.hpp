#pragma once
// `difflock analyze model --format json` as a library call, shared by the CLI and the Python
// binding (difflock.analyze_model). Schema: DESIGN.md section 6 (extend, never rename):
// params {J_e, J_w, N_IA, N_IW, r}, the matrices B, G, T, B_tilde, G_tilde as arrays of
// rows, then layout, locks, ratios, J_e_eqv, k, state_names, T_inv, G_tilde_forces,
// force_transform_exact.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/driveline/model.hpp"
#include "difflock/driveline/topology.hpp"

namespace difflock::driveline {

/// Model parameters: the DESIGN.md 3.1 truck in gear 9, then every "model.KEY=VALUE" of
/// `sets` (as `--set`). Throws InputError for an unknown key or a value out of range.
ModelParams resolve_model_params(const std::vector<std::string>& sets);

/// The JSON document of `analyze model` for an already derived model.
nlohmann::json model_json(const Topology& topo, const LockSet& locks, const ModelParams& p,
                          const DrivelineModel& m);

/// Loads `layout` (built-in name or TOML file), parses `locks` ("ia,iw_rear", "none",
/// "all"), derives the model and returns its JSON document. Throws InputError.
nlohmann::json model_json(const std::string& layout, const std::string& locks,
                          const std::vector<std::string>& sets);

}  // namespace difflock::driveline
