#include "difflock/plant/road.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "difflock/plant/random.hpp"

namespace difflock::plant {

namespace {
const std::vector<std::string> kRoadTypes{"split_mu", "gravel", "map", "uniform"};
std::vector<std::string> surface_names() {
  return {std::begin(kSurfaceNames), std::end(kSurfaceNames)};
}

Surface surface_or_throw(const std::string& name, const std::string& key) {
  Surface s;
  if (!builtin_surface(name, s)) {
    throw InputError({"", 0, key}, "unknown surface '" + name + "'");
  }
  return s;
}

FrictionMap constant_map(double mu) {
  FrictionMap m;
  m.d_m = {0.0, 1.0};
  m.mu = {mu, mu};
  m.uniform = true;
  return m;
}
}  // namespace

RoadParams road_from_config(const ConfigTable& t) {
  const RoadParams d;
  RoadParams p;
  const auto pos = NumberRule::positive();
  const auto nonneg = NumberRule::non_negative();
  p.type = t.string("type", d.type, kRoadTypes);
  p.grade_percent = t.number("grade_percent", d.grade_percent, NumberRule::closed(-100.0, 100.0));
  p.start_m = t.number("start_m", d.start_m, nonneg);
  p.approach_surface = t.string("approach_surface", d.approach_surface, surface_names());
  p.left_surface = t.string("left_surface", d.left_surface, surface_names());
  p.right_surface = t.string("right_surface", d.right_surface, surface_names());
  p.gravel_mean = t.number("gravel_mean", d.gravel_mean, NumberRule::any());
  p.gravel_std = t.number("gravel_std", d.gravel_std, nonneg);
  p.gravel_spacing_m = t.number("gravel_spacing_m", d.gravel_spacing_m, pos);
  p.gravel_length_m = t.number("gravel_length_m", d.gravel_length_m, pos);
  p.gravel_window = static_cast<int>(t.integer("gravel_window", d.gravel_window, 1, 100000));
  p.gravel_seed_left = static_cast<std::uint64_t>(
      t.integer("gravel_seed_left", static_cast<long long>(d.gravel_seed_left), 0));
  p.gravel_seed_right = static_cast<std::uint64_t>(
      t.integer("gravel_seed_right", static_cast<long long>(d.gravel_seed_right), 0));
  p.gravel_single_profile = t.boolean("gravel_single_profile", d.gravel_single_profile);
  p.gravel_surface = t.string("gravel_surface", d.gravel_surface, surface_names());
  p.map_file = t.string("map_file", d.map_file);
  p.map_surface = t.string("map_surface", d.map_surface, surface_names());
  p.map_loose = t.boolean("map_loose", d.map_loose);
  if (p.type == "map" && p.map_file.empty()) t.fail("map_file", "required when type = \"map\"");
  if (p.gravel_length_m < p.gravel_spacing_m) {
    t.fail("gravel_length_m", "must be at least gravel_spacing_m");
  }
  t.finish();
  return p;
}

void to_config(const RoadParams& p, toml::table& o) {
  o.insert_or_assign("type", p.type);
  o.insert_or_assign("grade_percent", p.grade_percent);
  o.insert_or_assign("start_m", p.start_m);
  o.insert_or_assign("approach_surface", p.approach_surface);
  o.insert_or_assign("left_surface", p.left_surface);
  o.insert_or_assign("right_surface", p.right_surface);
  o.insert_or_assign("gravel_mean", p.gravel_mean);
  o.insert_or_assign("gravel_std", p.gravel_std);
  o.insert_or_assign("gravel_spacing_m", p.gravel_spacing_m);
  o.insert_or_assign("gravel_length_m", p.gravel_length_m);
  o.insert_or_assign("gravel_window", static_cast<int64_t>(p.gravel_window));
  o.insert_or_assign("gravel_seed_left", static_cast<int64_t>(p.gravel_seed_left));
  o.insert_or_assign("gravel_seed_right", static_cast<int64_t>(p.gravel_seed_right));
  o.insert_or_assign("gravel_single_profile", p.gravel_single_profile);
  o.insert_or_assign("gravel_surface", p.gravel_surface);
  o.insert_or_assign("map_file", p.map_file);
  o.insert_or_assign("map_surface", p.map_surface);
  o.insert_or_assign("map_loose", p.map_loose);
}

std::vector<double> gravel_profile(double mean, double stddev, double spacing_m, double length_m,
                                   int window, std::uint64_t seed) {
  const auto n = static_cast<std::size_t>(std::llround(length_m / spacing_m)) + 1;
  const auto w = static_cast<std::size_t>(window);
  const std::size_t before = w / 2;          // movmean, even window: k/2 before ...
  const std::size_t after = w - 1 - before;  // ... and k/2 - 1 after (odd: symmetric)
  Rng rng(seed);
  std::vector<double> raw(n + before + after);
  for (double& x : raw)
    x = rng.normal(mean, stddev);
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    for (std::size_t j = 0; j < w; ++j)
      sum += raw[i + j];
    out[i] = std::max(sum / static_cast<double>(w), 0.0);
  }
  return out;
}

constexpr double kMaxMapDistance_m = 1e9;

void load_friction_csv(const std::filesystem::path& file, FrictionMap& left, FrictionMap& right) {
  const std::string name = file.string();
  std::ifstream in(file);
  if (!in) throw InputError({name, 0, ""}, "cannot open friction map");
  left = {};
  right = {};
  std::string line;
  int line_no = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (!header) {
      header = true;
      std::string h;
      for (char c : line) {
        if (c != ' ' && c != '\t') h += c;
      }
      if (h != "distance_m,mu_left,mu_right") {
        throw InputError({name, line_no, ""},
                         "expected the header 'distance_m,mu_left,mu_right', got '" + line + "'");
      }
      continue;
    }
    double v[3];
    std::stringstream ss(line);
    const char* cols[3] = {"distance_m", "mu_left", "mu_right"};
    for (int c = 0; c < 3; ++c) {
      std::string cell;
      if (!std::getline(ss, cell, ',')) {
        throw InputError({name, line_no, cols[c]}, "missing column");
      }
      try {
        std::size_t used = 0;
        v[c] = std::stod(cell, &used);
        if (cell.find_first_not_of(" \t", used) != std::string::npos)
          throw std::invalid_argument("");
      } catch (const std::exception&) {
        throw InputError({name, line_no, cols[c]}, "expected a number, got '" + cell + "'");
      }
      if (!std::isfinite(v[c])) throw InputError({name, line_no, cols[c]}, "must be finite");
      // A distance beyond a million km is a typo; bounding it also keeps d + 1 m (the
      // single-row extension below) and every row spacing representable.
      if (c == 0 && std::abs(v[c]) > kMaxMapDistance_m) {
        throw InputError({name, line_no, cols[c]}, "must be within [-1e9, 1e9] m");
      }
      if (c > 0 && v[c] < 0.0) throw InputError({name, line_no, cols[c]}, "must be >= 0");
    }
    std::string extra;
    if (std::getline(ss, extra, ',')) throw InputError({name, line_no, ""}, "more than 3 columns");
    if (!left.d_m.empty() && !(v[0] > left.d_m.back())) {
      throw InputError({name, line_no, "distance_m"}, "distance must be strictly increasing");
    }
    left.d_m.push_back(v[0]);
    left.mu.push_back(v[1]);
    right.d_m.push_back(v[0]);
    right.mu.push_back(v[2]);
  }
  if (!header) throw InputError({name, 0, ""}, "empty friction map");
  if (left.d_m.size() < 1) throw InputError({name, line_no, ""}, "friction map has no rows");
  if (left.d_m.size() == 1) {
    left.d_m.push_back(left.d_m[0] + 1.0);
    left.mu.push_back(left.mu[0]);
    right.d_m.push_back(right.d_m[0] + 1.0);
    right.mu.push_back(right.mu[0]);
  }
}

Road::Road(const RoadParams& p, const std::filesystem::path& base_dir) : params_(p) {
  grade_rad_ = std::atan(p.grade_percent / 100.0);
  start_m_ = p.start_m;
  approach_ = surface_or_throw(p.approach_surface, "road.approach_surface");
  if (p.type == "split_mu" || p.type == "uniform") {
    shape_[0] = surface_or_throw(p.left_surface, "road.left_surface");
    shape_[1] =
        p.type == "uniform" ? shape_[0] : surface_or_throw(p.right_surface, "road.right_surface");
    maps_[0] = constant_map(shape_[0].mu_peak);
    maps_[1] = constant_map(shape_[1].mu_peak);
  } else if (p.type == "gravel") {
    shape_[0] = shape_[1] = surface_or_throw(p.gravel_surface, "road.gravel_surface");
    const auto left = gravel_profile(p.gravel_mean, p.gravel_std, p.gravel_spacing_m,
                                     p.gravel_length_m, p.gravel_window, p.gravel_seed_left);
    const auto right =
        p.gravel_single_profile
            ? left
            : gravel_profile(p.gravel_mean, p.gravel_std, p.gravel_spacing_m, p.gravel_length_m,
                             p.gravel_window, p.gravel_seed_right);
    for (int k = 0; k < 2; ++k) {
      FrictionMap& m = maps_[k];
      m.mu = k == 0 ? left : right;
      m.d_m.resize(m.mu.size());
      for (std::size_t i = 0; i < m.mu.size(); ++i) {
        m.d_m[i] = start_m_ + p.gravel_spacing_m * static_cast<double>(i);
      }
      m.uniform = true;
    }
  } else if (p.type == "map") {
    shape_[0] = shape_[1] = surface_or_throw(p.map_surface, "road.map_surface");
    shape_[0].loose = shape_[1].loose = p.map_loose;
    std::filesystem::path file(p.map_file);
    if (file.is_relative() && !base_dir.empty()) file = base_dir / file;
    load_friction_csv(file, maps_[0], maps_[1]);
  } else {
    throw InputError({"", 0, "road.type"}, "unknown road type '" + p.type + "'");
  }
  for (FrictionMap& m : maps_) {
    if (m.uniform && m.d_m.size() >= 2) {
      m.step_m = (m.d_m.back() - m.d_m.front()) / static_cast<double>(m.d_m.size() - 1);
    }
  }
}

}  // namespace difflock::plant
