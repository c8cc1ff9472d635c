// `difflock analyze`: controller-side model analysis (thesis ch. 2 and 3.2.2.1).
//
//   difflock analyze model [--layout NAME|FILE] [--locks LIST] [--format table|json]
//                          [--set model.J_e=...]...
//   difflock analyze coupling [--format csv|json] [--out FILE [--force]] [--points N]
//                             [--k-min K] [--k-max K] [--set model.J_w=...]...
//   difflock analyze observability [--format table|json] [--set ...]...
// JSON schemas: DESIGN.md section 6 (extend, never rename). --out FILE is written through a
// temporary file and a rename; an existing FILE is overwritten only with --force.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "difflock/cli/commands.hpp"
#include "difflock/common/config.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/driveline/analysis.hpp"
#include "difflock/driveline/model.hpp"
#include "difflock/driveline/model_json.hpp"
#include "difflock/driveline/topology.hpp"

namespace difflock::cli {
namespace {

namespace dl = difflock::driveline;
using nlohmann::json;

struct AnalyzeOptions {
  std::string layout = "6x4";
  std::string locks = "none";
  std::string format = "table";
  std::string out;
  bool out_given = false;  // `--out ""` is an empty path, not standard output
  bool force = false;
  std::vector<std::string> sets;
  int points = 61;
  double k_min = 1e-2;
  double k_max = 1e3;
};

dl::ModelParams resolve_params(const std::vector<std::string>& sets) {
  return dl::resolve_model_params(sets);
}

std::string fmt(double x, int width = 13) {
  std::ostringstream os;
  os << std::setw(width) << std::setprecision(6) << x;
  return os.str();
}

void print_matrix(std::ostream& os, const std::string& title, const Eigen::MatrixXd& m,
                  const std::vector<std::string>& row_names,
                  const std::vector<std::string>& col_names) {
  os << title << "\n" << std::setw(10) << "";
  for (const auto& c : col_names)
    os << std::setw(13) << c;
  os << "\n";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    os << std::setw(10) << row_names.at(static_cast<std::size_t>(i));
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      os << fmt(m(i, j));
    os << "\n";
  }
  os << "\n";
}

int run_model(const AnalyzeOptions& o) {
  const dl::Topology topo = dl::load_layout(o.layout);
  const dl::LockSet locks = dl::parse_locks(topo, o.locks);
  const dl::ModelParams p = resolve_params(o.sets);
  const dl::DrivelineModel m = dl::derive_model(topo, locks, p);
  const double n_total = dl::total_ratios(topo)(0);
  const double j_eqv = p.J_e * n_total * n_total;

  std::vector<std::string> wheels, inputs{"T_e"}, forces;
  for (int w = 1; w <= m.n_wheels; ++w) {
    wheels.push_back("omega_" + std::to_string(w));
    inputs.push_back("T_b" + std::to_string(w));
    forces.push_back("F_" + std::to_string(w));
  }
  if (o.format == "json") {
    std::cout << dl::model_json(topo, locks, p, m).dump(2) << "\n";
    return kExitOk;
  }
  std::ostream& os = std::cout;
  os << "driveline " << topo.name() << ", locked: " << dl::format_locks(topo, locks) << "\n";
  os << "  J_e = " << p.J_e << " kg m^2 (at the transmission output), J_w = " << p.J_w
     << " kg m^2, r = " << p.r << " m\n";
  for (const auto& d : topo.differentials())
    os << "  N_" << d.name << " = " << d.ratio << "\n";
  os << "  J_e^eqv = J_e * " << n_total << "^2 = " << j_eqv
     << " kg m^2, k = J_e^eqv/J_w = " << j_eqv / p.J_w << "\n\n";
  print_matrix(os, "B [1/(kg m^2)]: d(omega)/dt per [T_e, T_b] in N m", m.B, wheels, inputs);
  print_matrix(os, "G [m/(kg m^2)]: d(omega)/dt per tire force in N", m.G, wheels, forces);
  print_matrix(os, "T [-]: transformed states from wheel speeds", m.T, m.state_names, wheels);
  print_matrix(os, "B_tilde = T B [1/(kg m^2)]", m.B_tilde, m.state_names, inputs);
  print_matrix(os, "G_tilde = T G [m/(kg m^2)]", m.G_tilde, m.state_names, forces);
  print_matrix(os, "T_inv [-]: wheel speeds from transformed states", m.T_inv, wheels,
               m.state_names);
  return kExitOk;
}

int run_coupling(const AnalyzeOptions& o) {
  std::filesystem::path out_file;
  if (o.out_given) out_file = check_output_file(o.out, o.force);
  // Every point is a row (and a model evaluation); a figure needs a few hundred.
  constexpr int kMaxPoints = 100000;
  if (o.points < 2 || o.points > kMaxPoints) {
    throw InputError({"command line", 0, "--points"},
                     "needs 2.." + std::to_string(kMaxPoints) + " points");
  }
  // k = J_e^eqv / J_w: 1e-9..1e9 spans every vehicle with decades to spare, and keeps the
  // log grid's exponents finite.
  if (!(o.k_min >= 1e-9 && o.k_max > o.k_min && o.k_max <= 1e9)) {
    throw InputError({"command line", 0, "--k-min"},
                     "needs 1e-9 <= --k-min < --k-max <= 1e9 (k = J_e^eqv / J_w)");
  }
  const dl::Topology topo = dl::builtin_layout("6x4");
  const dl::ModelParams p = resolve_params(o.sets);
  const auto curves = dl::coupling_curves(topo, dl::log_grid(o.k_min, o.k_max, o.points), p);
  std::ostringstream os;
  os << std::setprecision(17);
  if (o.format == "json") {
    json j;
    j["k"] = json::array();
    j["open_ratio"] = json::array();
    j["locked_beta_ratio"] = json::array();
    j["locked_delta_ratio"] = json::array();
    for (const auto& c : curves) {
      j["k"].push_back(c.k);
      j["open_ratio"].push_back(c.open_ratio);
      j["locked_beta_ratio"].push_back(c.locked_beta_ratio);
      j["locked_delta_ratio"].push_back(c.locked_delta_ratio);
    }
    os << j.dump(2) << "\n";
  } else {
    os << "k,open_ratio,locked_beta_ratio,locked_delta_ratio\n";
    for (const auto& c : curves) {
      os << c.k << "," << c.open_ratio << "," << c.locked_beta_ratio << "," << c.locked_delta_ratio
         << "\n";
    }
  }
  if (!o.out_given) {
    std::cout << os.str();
  } else {
    std::filesystem::create_directories(out_file.parent_path());
    write_file_atomically(check_output_file(out_file, o.force), os.str());
  }
  return kExitOk;
}

int run_observability(const AnalyzeOptions& o) {
  const dl::Topology topo = dl::builtin_layout("6x4");
  const dl::ModelParams p = resolve_params(o.sets);
  const auto open = dl::wheel_force_observability(dl::derive_model(topo, {}, p));
  const auto locked =
      dl::wheel_force_observability(dl::derive_model(topo, dl::parse_locks(topo, "ia"), p));
  std::vector<double> null_vector;
  if (locked.null_space.cols() > 0) {
    for (Eigen::Index i = 0; i < locked.null_space.rows(); ++i) {
      null_vector.push_back(locked.null_space(i, 0));
    }
  }
  const std::vector<std::string> names{"omega_1", "omega_2", "omega_3", "omega_4",
                                       "F_1",     "F_2",     "F_3",     "F_4"};
  if (o.format == "json") {
    json j;
    j["rank_open"] = open.rank;
    j["rank_ia_locked"] = locked.rank;
    j["null_vector"] = null_vector;
    j["states"] = names;
    j["n_states"] = 8;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << "estimator states z = [omega_1..4 (rad/s), F_1..4 (N)], random-walk forces,\n"
               "wheel speeds measured (thesis (3.11)); observability matrix (3.12)\n"
            << "  rank, all open:  " << open.rank << " of 8\n"
            << "  rank, IA locked: " << locked.rank << " of 8\n";
  if (!null_vector.empty()) {
    std::cout << "  unobservable direction (IA locked), cf. (3.17):\n";
    for (std::size_t i = 0; i < names.size(); ++i) {
      std::cout << "    " << std::setw(8) << names[i] << fmt(null_vector[i]) << "\n";
    }
    std::cout << "  i.e. the front/rear force split (F_1+F_2-F_3-F_4)/2 (3.18)\n";
  }
  return kExitOk;
}

}  // namespace

void add_analyze(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("analyze", "Analyze the controller-side driveline model");
  cmd->require_subcommand(1);
  auto opts = std::make_shared<AnalyzeOptions>();
  const std::string set_help =
      "Override a model parameter: model.J_e (kg m^2 at the transmission output; default "
      "5.2*2.08^2 = 22.497, gear 9), model.J_w (kg m^2, default 50), model.r (m, default 0.5)";

  auto* model = cmd->add_subcommand(
      "model", "Print B, G (wheel coordinates) and T, B_tilde, G_tilde (thesis (2.11)-(2.16))");
  model
      ->add_option("--layout", opts->layout,
                   "Built-in layout (4x2, 6x4, 6x6, 8x8) or a TOML file with [driveline]")
      ->capture_default_str();
  model
      ->add_option("--locks", opts->locks,
                   "Locked differentials: none, all, or names such as ia,iw_rear")
      ->capture_default_str();
  model->add_option("--format", opts->format, "Output format")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  model->add_option("--set", opts->sets, set_help);
  model->callback([opts, &action] { action = [opts] { return run_model(*opts); }; });

  auto* coupling = cmd->add_subcommand(
      "coupling",
      "Coupling ratios (2.17), (2.19) of the 6x4 on a log-spaced k = J_e^eqv/J_w grid (Fig. 2.10)");
  coupling->add_option("--format", opts->format, "Output format (default csv)")
      ->check(CLI::IsMember({"csv", "json"}));
  coupling->add_option("--out", opts->out, "Write to FILE instead of standard output");
  coupling->add_flag("--force", opts->force,
                     "Overwrite --out FILE if it exists (never a directory or a forbidden path)");
  coupling->add_option("--points", opts->points, "Number of k values")->capture_default_str();
  coupling->add_option("--k-min", opts->k_min, "Smallest k")->capture_default_str();
  coupling->add_option("--k-max", opts->k_max, "Largest k")->capture_default_str();
  coupling->add_option("--set", opts->sets, set_help + " (J_e is set from k)");
  coupling->callback([opts, coupling, &action] {
    opts->out_given = coupling->count("--out") > 0;
    if (opts->format == "table") opts->format = "csv";
    action = [opts] { return run_coupling(*opts); };
  });

  auto* obs = cmd->add_subcommand(
      "observability",
      "Rank of the wheel-speed + tire-force estimator (3.14), open and IA locked, and the "
      "null vector (3.17)");
  obs->add_option("--format", opts->format, "Output format")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();
  obs->add_option("--set", opts->sets, set_help);
  obs->callback([opts, &action] { action = [opts] { return run_observability(*opts); }; });
}

}  // namespace difflock::cli
