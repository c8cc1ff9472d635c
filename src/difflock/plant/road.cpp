#include "difflock/plant/road.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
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
  using R = NumberRule;
  // Peak friction of rubber on any road surface: ice 0.05..0.1, dry asphalt 0.8..1.2; 2 is
  // beyond racing slicks. Negative friction does not exist.
  const R mu = R::closed(0.0, 2.0, "peak friction of rubber on any road");
  p.type = t.string("type", d.type, kRoadTypes);
  p.grade_percent =
      t.number("grade_percent", d.grade_percent,
               R::closed(-50.0, 50.0, "steepest public roads: 35 %; off-road truck limit"));
  p.start_m =
      t.number("start_m", d.start_m, R::closed(0.0, kMaxRoadLength_m, "a road under 100 km"));
  p.approach_surface = t.string("approach_surface", d.approach_surface, surface_names());
  p.left_surface = t.string("left_surface", d.left_surface, surface_names());
  p.right_surface = t.string("right_surface", d.right_surface, surface_names());
  p.gravel_mean = t.number("gravel_mean", d.gravel_mean, mu);
  p.gravel_std = t.number("gravel_std", d.gravel_std,
                          R::closed(0.0, 2.0, "a spread of friction values, within mu's range"));
  p.gravel_spacing_m = t.number("gravel_spacing_m", d.gravel_spacing_m,
                                R::closed(0.01, 100.0, "samples 1 cm..100 m apart"));
  p.gravel_length_m = t.number("gravel_length_m", d.gravel_length_m,
                               R::above(0.0, kMaxRoadLength_m, "a road under 100 km"));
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
  p.map_fnv1a = t.string("map_fnv1a", d.map_fnv1a);
  if (p.type == "map" && p.map_file.empty()) t.fail("map_file", "required when type = \"map\"");
  if (p.gravel_length_m < p.gravel_spacing_m) {
    t.fail("gravel_length_m", "must be at least gravel_spacing_m");
  }
  // Each profile holds length / spacing + window samples, twice over while it is built.
  const double samples = p.gravel_length_m / p.gravel_spacing_m + p.gravel_window;
  if (samples > static_cast<double>(kMaxProfileSamples)) {
    t.fail(t.has("gravel_spacing_m") && !t.has("gravel_length_m") ? "gravel_spacing_m"
                                                                  : "gravel_length_m",
           "gravel_length_m / gravel_spacing_m + gravel_window = " +
               std::to_string(static_cast<long long>(samples)) + " samples per profile; at most " +
               std::to_string(kMaxProfileSamples));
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
  if (!p.map_fnv1a.empty()) o.insert_or_assign("map_fnv1a", p.map_fnv1a);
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
/// A friction map of kMaxProfileSamples rows is some 30 MB of text.
constexpr std::uintmax_t kMaxMapBytes = 64u << 20;

namespace {

std::string fnv1a_hex(std::string_view bytes) {
  // FNV-1a, 64 bit (offset basis and prime of the published FNV specification).
  std::uint64_t h = 14695981039346656037ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

std::string load_friction_csv(const std::filesystem::path& file, FrictionMap& left,
                              FrictionMap& right) {
  const std::string name = file.string();
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (!ec && size > kMaxMapBytes) {
    throw InputError({name, 0, ""}, "friction map is " + std::to_string(size) + " bytes; at most " +
                                        std::to_string(kMaxMapBytes));
  }
  std::ifstream file_in(file, std::ios::binary);
  if (!file_in) throw InputError({name, 0, ""}, "cannot open friction map");
  const std::string bytes(std::istreambuf_iterator<char>(file_in), {});
  std::string_view body(bytes);
  // A UTF-8 byte order mark (spreadsheet exports write one) is not part of the header.
  if (body.starts_with("\xEF\xBB\xBF")) body.remove_prefix(3);
  std::istringstream in{std::string(body)};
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
                         "expected the header 'distance_m,mu_left,mu_right', got '" +
                             escaped_excerpt(line, 60, ExcerptBytes::ascii_only) + "'");
      }
      continue;
    }
    if (left.d_m.size() >= static_cast<std::size_t>(kMaxProfileSamples)) {
      throw InputError({name, line_no, ""},
                       "more than " + std::to_string(kMaxProfileSamples) + " rows");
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
        throw InputError(
            {name, line_no, cols[c]},
            "expected a number, got '" + escaped_excerpt(cell, 40, ExcerptBytes::ascii_only) + "'");
      }
      if (!std::isfinite(v[c])) throw InputError({name, line_no, cols[c]}, "must be finite");
      // A distance beyond a million km is a typo; bounding it also keeps d + 1 m (the
      // single-row extension below) and every row spacing representable.
      if (c == 0 && std::abs(v[c]) > kMaxMapDistance_m) {
        throw InputError({name, line_no, cols[c]}, "must be within [-1e9, 1e9] m");
      }
      if (c > 0 && v[c] < 0.0) throw InputError({name, line_no, cols[c]}, "must be >= 0");
      if (c > 0 && v[c] > 2.0) {
        throw InputError({name, line_no, cols[c]},
                         "must be <= 2 (peak friction of rubber on any road)");
      }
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
  return fnv1a_hex(bytes);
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
    map_fnv1a_ = load_friction_csv(file, maps_[0], maps_[1]);
    if (!p.map_fnv1a.empty() && p.map_fnv1a != map_fnv1a_) {
      throw InputError({"", 0, "road.map_fnv1a"},
                       "the friction map " + file.string() +
                           " has changed since this "
                           "configuration was written (its FNV-1a is " +
                           map_fnv1a_ + ", recorded " + p.map_fnv1a +
                           "); restore it, or remove road.map_fnv1a to accept it");
    }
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
