#include "difflock/driveline/topology.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

namespace difflock::driveline {
namespace {

InputLocation with_key(InputLocation where, const std::string& suffix) {
  if (!suffix.empty()) where.key = where.key.empty() ? suffix : where.key + "." + suffix;
  return where;
}

/// "wheel3" -> 3; anything else -> nullopt.
std::optional<int> parse_wheel(std::string_view s) {
  constexpr std::string_view prefix = "wheel";
  if (s.size() <= prefix.size() || s.substr(0, prefix.size()) != prefix) return std::nullopt;
  int n = 0;
  for (char c : s.substr(prefix.size())) {
    if (std::isdigit(static_cast<unsigned char>(c)) == 0) return std::nullopt;
    n = n * 10 + (c - '0');
    if (n > 1000) return std::nullopt;
  }
  return n;
}

bool valid_name(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) == 0 && c != '_' && c != '-') return false;
  }
  return !parse_wheel(s).has_value();
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string best = closest_match(word, candidates);
  return best.empty() ? std::string() : " (did you mean '" + best + "'?)";
}

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += sep;
    out += v[i];
  }
  return out;
}

DifferentialSpec spec(std::string name, double ratio, std::string a, std::string b) {
  DifferentialSpec s;
  s.name = std::move(name);
  s.ratio = ratio;
  s.out = {std::move(a), std::move(b)};
  return s;
}

}  // namespace

Topology::Topology(std::string name, std::string_view root,
                   const std::vector<DifferentialSpec>& specs, const InputLocation& root_where)
    : name_(std::move(name)) {
  if (specs.empty()) throw InputError(root_where, "a driveline needs at least one differential");
  if (specs.size() > kMaxDifferentials) {
    throw InputError(root_where, "at most " + std::to_string(kMaxDifferentials) +
                                     " differentials are supported, got " +
                                     std::to_string(specs.size()));
  }
  std::map<std::string, std::size_t, std::less<>> by_name;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const DifferentialSpec& s = specs[i];
    if (!valid_name(s.name)) {
      throw InputError(s.where, "differential name '" + s.name +
                                    "' must be letters, digits, '_' or '-' and not 'wheelN'");
    }
    if (!by_name.emplace(s.name, i).second) {
      throw InputError(s.where, "duplicate differential name '" + s.name + "'");
    }
    names.push_back(s.name);
    if (!(std::isfinite(s.ratio) && s.ratio > 0.0)) {
      std::ostringstream os;
      os << "gear ratio of '" << s.name << "' must be a number > 0, got " << s.ratio;
      throw InputError(with_key(s.where, "ratio"), os.str());
    }
    if (!(std::isfinite(s.input_inertia_kgm2) && s.input_inertia_kgm2 > 0.0)) {
      std::ostringstream os;
      os << "input shaft inertia of '" << s.name << "' must be a number > 0 kg m^2, got "
         << s.input_inertia_kgm2;
      throw InputError(with_key(s.where, "input_inertia_kgm2"), os.str());
    }
  }
  const auto root_it = by_name.find(root);
  if (root_it == by_name.end()) {
    throw InputError(root_where, "root differential '" + std::string(root) + "' is not defined" +
                                     did_you_mean(root, names));
  }

  // Resolve outputs; every differential but the root must be an output exactly once.
  const int n_wheels = static_cast<int>(specs.size()) + 1;
  struct Resolved {
    bool is_wheel;
    std::size_t index;  // spec index or 0-based wheel
  };
  std::vector<std::array<Resolved, 2>> resolved(specs.size());
  std::vector<int> parent_of(specs.size(), -1);
  std::vector<int> wheel_owner(static_cast<std::size_t>(n_wheels), -1);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    for (int side = 0; side < 2; ++side) {
      const auto sd = static_cast<std::size_t>(side);
      const std::string& o = specs[i].out[sd];
      const InputLocation& w = specs[i].where_out[sd];
      if (o.empty()) {
        throw InputError(w, "differential '" + specs[i].name + "' needs two outputs; output '" +
                                (side == 0 ? "a" : "b") + "' is missing");
      }
      if (const auto wheel = parse_wheel(o)) {
        if (*wheel < 1 || *wheel > n_wheels) {
          throw InputError(w, "wheel number " + std::to_string(*wheel) + " is out of range 1.." +
                                  std::to_string(n_wheels) + " (a tree with " +
                                  std::to_string(specs.size()) + " differentials drives " +
                                  std::to_string(n_wheels) + " wheels)");
        }
        auto& owner = wheel_owner[static_cast<std::size_t>(*wheel - 1)];
        if (owner >= 0) {
          throw InputError(w, "wheel" + std::to_string(*wheel) + " is already an output of '" +
                                  specs[static_cast<std::size_t>(owner)].name + "'");
        }
        owner = static_cast<int>(i);
        resolved[i][sd] = {true, static_cast<std::size_t>(*wheel - 1)};
        continue;
      }
      const auto it = by_name.find(o);
      if (it == by_name.end()) {
        throw InputError(w, "output '" + o + "' is neither a differential nor 'wheelN'" +
                                did_you_mean(o, names));
      }
      const std::size_t child = it->second;
      if (child == root_it->second || child == i) {
        throw InputError(w, "output '" + o + "' of '" + specs[i].name +
                                "' would make a cycle (it is the root or itself)");
      }
      if (parent_of[child] >= 0) {
        throw InputError(w, "differential '" + o + "' is already an output of '" +
                                specs[static_cast<std::size_t>(parent_of[child])].name + "'");
      }
      parent_of[child] = static_cast<int>(i);
      resolved[i][sd] = {false, child};
    }
  }

  // Pre-order numbering from the root; anything not reached sits on a cycle.
  std::vector<int> order_of(specs.size(), -1);
  std::vector<std::size_t> order;
  std::vector<std::size_t> stack{root_it->second};
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    order_of[i] = static_cast<int>(order.size());
    order.push_back(i);
    for (int side = 1; side >= 0; --side) {
      const Resolved& r = resolved[i][static_cast<std::size_t>(side)];
      if (!r.is_wheel) stack.push_back(r.index);
    }
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (order_of[i] < 0) {
      throw InputError(specs[i].where, "differential '" + specs[i].name +
                                           "' is not reachable from the root '" +
                                           std::string(root) + "' (the outputs form a cycle)");
    }
  }
  for (int w = 0; w < n_wheels; ++w) {
    if (wheel_owner[static_cast<std::size_t>(w)] < 0) {
      throw InputError(root_where, "wheel" + std::to_string(w + 1) +
                                       " is not an output of any differential (wheels must be "
                                       "numbered 1.." +
                                       std::to_string(n_wheels) + ")");
    }
  }

  diffs_.resize(specs.size());
  wheel_shaft_.assign(static_cast<std::size_t>(n_wheels), -1);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const DifferentialSpec& s = specs[order[k]];
    Differential& d = diffs_[k];
    d.name = s.name;
    d.ratio = s.ratio;
    d.input_inertia_kgm2 = s.input_inertia_kgm2;
    for (int side = 0; side < 2; ++side) {
      const Resolved& r = resolved[order[k]][static_cast<std::size_t>(side)];
      Output& o = d.out[static_cast<std::size_t>(side)];
      if (r.is_wheel) {
        o = {Output::Kind::wheel, static_cast<int>(r.index)};
        wheel_shaft_[r.index] = output_shaft(static_cast<int>(k), side);
      } else {
        const int child = order_of[r.index];
        o = {Output::Kind::differential, child};
        diffs_[static_cast<std::size_t>(child)].parent = static_cast<int>(k);
        diffs_[static_cast<std::size_t>(child)].parent_side = side;
      }
    }
  }
}

std::optional<int> Topology::find(std::string_view name) const {
  for (std::size_t d = 0; d < diffs_.size(); ++d) {
    if (diffs_[d].name == name) return static_cast<int>(d);
  }
  return std::nullopt;
}

std::vector<std::string> Topology::differential_names() const {
  std::vector<std::string> out;
  for (const auto& d : diffs_)
    out.push_back(d.name);
  return out;
}

int Topology::input_shaft(int d) const {
  const Differential& diff = differential(d);
  return diff.parent < 0 ? root_shaft() : output_shaft(diff.parent, diff.parent_side);
}

std::pair<int, int> Topology::wheel_parent(int wheel) const {
  const int shaft = wheel_shaft(wheel);
  return {(shaft - 1) / 2, (shaft - 1) % 2};
}

std::vector<int> Topology::branch_wheels(int d, int side) const {
  std::vector<int> out;
  std::vector<Output> stack{differential(d).out.at(static_cast<std::size_t>(side))};
  while (!stack.empty()) {
    const Output o = stack.back();
    stack.pop_back();
    if (o.kind == Output::Kind::wheel) {
      out.push_back(o.index);
    } else {
      for (const Output& c : differential(o.index).out)
        stack.push_back(c);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string Topology::shaft_label(int shaft) const {
  if (shaft == root_shaft()) return "root";
  const int d = (shaft - 1) / 2;
  const int side = (shaft - 1) % 2;
  const Output& o = differential(d).out.at(static_cast<std::size_t>(side));
  const std::string out = differential(d).name + (side == 0 ? ".a" : ".b");
  if (o.kind == Output::Kind::wheel) return "wheel" + std::to_string(o.index + 1);
  return out + "=" + differential(o.index).name + ".in";
}

std::vector<std::string> builtin_layout_names() {
  return {"4x2", "6x4", "6x6", "8x8"};
}

Topology builtin_layout(std::string_view name, const InputLocation& where) {
  const double ia = kDefaultRatioIA;
  const double iw = kDefaultRatioIW;
  const double tc = kDefaultRatioTC;
  if (name == "4x2") return Topology("4x2", "iw", {spec("iw", iw, "wheel1", "wheel2")});
  if (name == "6x4") {
    return Topology(
        "6x4", "ia",
        {spec("ia", ia, "iw_front", "iw_rear"), spec("iw_front", iw, "wheel1", "wheel2"),
         spec("iw_rear", iw, "wheel3", "wheel4")});
  }
  if (name == "6x6") {
    return Topology(
        "6x6", "tc",
        {spec("tc", tc, "iw_steer", "ia"), spec("iw_steer", iw, "wheel5", "wheel6"),
         spec("ia", ia, "iw_front", "iw_rear"), spec("iw_front", iw, "wheel1", "wheel2"),
         spec("iw_rear", iw, "wheel3", "wheel4")});
  }
  if (name == "8x8") {
    return Topology(
        "8x8", "tc",
        {spec("tc", tc, "ia_steer", "ia"), spec("ia_steer", ia, "iw_steer1", "iw_steer2"),
         spec("iw_steer1", iw, "wheel5", "wheel6"), spec("iw_steer2", iw, "wheel7", "wheel8"),
         spec("ia", ia, "iw_front", "iw_rear"), spec("iw_front", iw, "wheel1", "wheel2"),
         spec("iw_rear", iw, "wheel3", "wheel4")});
  }
  throw InputError(where, "unknown driveline layout '" + std::string(name) + "' (choose " +
                              join(builtin_layout_names()) + ", or give a TOML layout file)" +
                              did_you_mean(name, builtin_layout_names()));
}

Topology from_config(const ConfigTable& t, bool finish) {
  if (t.has("layout")) {
    const std::string layout = t.string("layout", "6x4");
    const InputLocation where = t.where("layout");
    if (finish) t.finish();
    return builtin_layout(layout, where);
  }
  if (!t.has("root") && !t.has("differentials")) {
    // Mark the keys this table could have held as known, so that finish() can suggest
    // one for a misspelt key ("layot" -> "did you mean 'layout'?").
    (void)t.string("layout", "6x4");
    (void)t.string("root", "");
    if (finish) t.finish();
    return builtin_layout("6x4");
  }
  if (!t.has("root")) t.fail("root", "a custom driveline needs 'root' (the first differential)");
  const std::string root = t.string("root", "");
  const InputLocation root_where = t.where("root");
  if (!t.has("differentials")) {
    t.fail("differentials", "a custom driveline needs a [" + t.path() + ".differentials] table");
  }
  const ConfigTable diffs = t.table("differentials");
  std::vector<DifferentialSpec> specs;
  for (const auto& [key, node] : diffs.raw()) {
    const std::string name(key.str());
    if (!node.is_table()) {
      diffs.fail(name, "expected a table [" + diffs.path() + "." + name + "] for a differential");
    }
    const ConfigTable d = diffs.table(name);
    DifferentialSpec s;
    s.name = name;
    s.where = diffs.where(name);
    s.ratio =
        d.required_number("ratio", NumberRule::above(0.0, 20.0, "differential ratios: 1..7.2"));
    s.input_inertia_kgm2 = d.number("input_inertia_kgm2", kDefaultShaftInertia_kgm2,
                                    NumberRule::above(0.0, 50.0, "a differential box"));
    if (!d.has("out_a")) d.fail("out_a", "differential '" + name + "' needs two outputs");
    if (!d.has("out_b")) d.fail("out_b", "differential '" + name + "' needs two outputs");
    s.out = {d.string("out_a", ""), d.string("out_b", "")};
    s.where_out = {d.where("out_a"), d.where("out_b")};
    d.finish();
    specs.push_back(std::move(s));
  }
  diffs.finish();
  if (finish) t.finish();
  return Topology(t.file(), root, specs, root_where);
}

void to_config(const Topology& topo, toml::table& table) {
  table.insert_or_assign("root", topo.differential(0).name);
  toml::table diffs;
  for (const Differential& d : topo.differentials()) {
    toml::table one;
    one.insert_or_assign("ratio", d.ratio);
    one.insert_or_assign("input_inertia_kgm2", d.input_inertia_kgm2);
    const char* keys[2] = {"out_a", "out_b"};
    for (std::size_t side = 0; side < 2; ++side) {
      const Output& o = d.out[side];
      one.insert_or_assign(keys[side], o.kind == Output::Kind::wheel
                                           ? "wheel" + std::to_string(o.index + 1)
                                           : topo.differential(o.index).name);
    }
    diffs.insert_or_assign(d.name, std::move(one));
  }
  table.insert_or_assign("differentials", std::move(diffs));
}

Topology load_layout(std::string_view name_or_file) {
  const auto names = builtin_layout_names();
  if (std::find(names.begin(), names.end(), name_or_file) != names.end()) {
    return builtin_layout(name_or_file);
  }
  std::error_code ec;
  const std::filesystem::path path{std::string(name_or_file)};
  if (!std::filesystem::is_regular_file(path, ec)) {
    return builtin_layout(name_or_file, {"command line", 0, "--layout"});
  }
  const ConfigDocument doc = load_config_file(path);
  const ConfigTable root(doc);
  if (!root.has("driveline")) root.fail("driveline", "a layout file needs a [driveline] table");
  Topology topo = from_config(root.table("driveline"));
  root.finish();
  return topo;
}

LockSet LockSet::all(const Topology& topo) {
  LockSet s;
  for (int d = 0; d < topo.n_differentials(); ++d)
    s.set(d);
  return s;
}

LockSet parse_locks(const Topology& topo, std::string_view list, const InputLocation& where) {
  std::string text(list);
  text.erase(std::remove_if(text.begin(), text.end(),
                            [](char c) { return std::isspace(static_cast<unsigned char>(c)); }),
             text.end());
  if (text == "none" || text.empty()) return LockSet::none();
  if (text == "all") return LockSet::all(topo);
  LockSet locks;
  const auto names = topo.differential_names();
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string name = text.substr(start, comma - start);
    if (name.empty()) throw InputError(where, "empty name in lock list '" + text + "'");
    const auto d = topo.find(name);
    if (!d) {
      throw InputError(where, "no differential '" + name + "' in driveline '" + topo.name() +
                                  "' (it has " + join(names) + "; or use none/all)" +
                                  did_you_mean(name, names));
    }
    if (locks.locked(*d)) throw InputError(where, "differential '" + name + "' listed twice");
    locks.set(*d);
    start = comma + 1;
  }
  return locks;
}

LockSet locks_from_config(const Topology& topo, const ConfigTable& table, std::string_view key,
                          const LockSet& fallback) {
  if (!table.has(key)) {
    (void)table.string(key, "");  // records the key as known
    return fallback;
  }
  return parse_locks(topo, table.string(key, ""), table.where(key));
}

std::string format_locks(const Topology& topo, const LockSet& locks) {
  std::vector<std::string> out;
  for (int d = 0; d < topo.n_differentials(); ++d) {
    if (locks.locked(d)) out.push_back(topo.differential(d).name);
  }
  return out.empty() ? std::string("none") : join(out, ",");
}

Eigen::MatrixXd constraint_matrix(const Topology& topo, const LockSet& locks) {
  const int n = topo.n_differentials();
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n + locks.count(), topo.n_shafts());
  int row = 0;
  for (int d = 0; d < n; ++d) {
    const double ratio = topo.differential(d).ratio;
    const int in = topo.input_shaft(d);
    const int a = Topology::output_shaft(d, 0);
    const int b = Topology::output_shaft(d, 1);
    if (locks.locked(d)) {
      c(row, in) = 1.0;
      c(row, a) = -ratio;
      ++row;
      c(row, a) = 1.0;
      c(row, b) = -1.0;
      ++row;
    } else {
      c(row, in) = 1.0;
      c(row, a) = -0.5 * ratio;
      c(row, b) = -0.5 * ratio;
      ++row;
    }
  }
  return c;
}

Eigen::MatrixXd shafts_from_wheels(const Topology& topo) {
  const int n = topo.n_differentials();
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(topo.n_shafts(), topo.n_wheels());
  for (int w = 0; w < topo.n_wheels(); ++w)
    p(topo.wheel_shaft(w), w) = 1.0;
  // Pre-order puts children after parents, so walking backwards fills outputs first.
  for (int d = n - 1; d >= 0; --d) {
    const double ratio = topo.differential(d).ratio;
    p.row(topo.input_shaft(d)) =
        0.5 * ratio * (p.row(Topology::output_shaft(d, 0)) + p.row(Topology::output_shaft(d, 1)));
  }
  return p;
}

Eigen::MatrixXd null_space(const Eigen::MatrixXd& a) {
  if (a.rows() == 0) return Eigen::MatrixXd::Identity(a.cols(), a.cols());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  const double tol = kNullSpaceTolerance * (s.size() > 0 ? s(0) : 0.0);
  Eigen::Index rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s(i) > tol) ++rank;
  }
  return svd.matrixV().rightCols(a.cols() - rank);
}

Eigen::MatrixXd constraint_null_basis(const Topology& topo, const LockSet& locks) {
  return null_space(constraint_matrix(topo, locks));
}

}  // namespace difflock::driveline
