#pragma once
// Roads: per-track friction along the distance travelled (DESIGN.md section 3.5, thesis 4.2).
//
// A road is a constant grade, a high-friction approach (so the truck starts at steady
// state) and, from `start_m` on, one friction map per track (left, right). A map gives the
// peak friction mu(d) and the tire shape (B, C, E) of its surface. Built-in roads:
//  - split_mu: left track ice, right track wet tarmac from start_m on (thesis Fig. 4.1a);
//  - gravel: mu(d) of (4.1): N(mean, std^2) samples every spacing_m over length_m, moving
//    mean over `window` samples, clipped at 0; independent left/right profiles by default,
//    `single_profile = true` uses one profile for both tracks (the thesis literally);
//  - map: a user CSV file "distance_m,mu_left,mu_right" (header line, strictly increasing
//    distance, finite non-negative mu), linear interpolation, held constant past the ends.
// Every axle reads the map at its own distance, so the rear tandem axle sees what the
// front one saw tandem_spacing_m earlier.

#include <toml++/toml.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/plant/tire.hpp"

namespace difflock::plant {

/// `[road]` table.
struct RoadParams {
  std::string type = "split_mu";         ///< "split_mu", "gravel", "map", "uniform"
  double grade_percent = 10.0;           ///< rise per run, 10 % = atan(0.1)
  double start_m = 20.0;                 ///< road distance where the low-friction section begins
  std::string approach_surface = "dry";  ///< surface before start_m (mu = its D)
  // split_mu (and uniform: left_surface on both tracks)
  std::string left_surface = "ice";
  std::string right_surface = "wet";
  // gravel, (4.1)
  double gravel_mean = 0.20;
  double gravel_std = 0.30;
  double gravel_spacing_m = 0.1;
  double gravel_length_m = 300.0;
  int gravel_window = 10;
  std::uint64_t gravel_seed_left = 1;
  std::uint64_t gravel_seed_right = 2;
  bool gravel_single_profile = false;
  std::string gravel_surface = "gravel";  ///< tire shape used with mu(d)
  // map
  std::string map_file;             ///< CSV path (relative to the config file's folder)
  std::string map_surface = "dry";  ///< tire shape used with the map's mu
  bool map_loose = false;           ///< loose surface: gravel rolling resistance
  /// FNV-1a 64 hash of the map file's bytes, 16 hex digits. Written into the resolved
  /// config.toml; when set, Road refuses a map file whose content has changed since.
  std::string map_fnv1a;

  friend bool operator==(const RoadParams&, const RoadParams&) = default;
};

/// Longest road section (start_m, gravel_length_m, map distances) accepted: 100 km.
inline constexpr double kMaxRoadLength_m = 1e5;
/// Most samples in one gravel profile or friction map (8 MB of doubles each).
inline constexpr long long kMaxProfileSamples = 1000000;

RoadParams road_from_config(const ConfigTable& road_table);
void to_config(const RoadParams& p, toml::table& out);

enum class Track : int { left = 0, right = 1 };

/// Friction seen by one tire at one point.
struct TrackPoint {
  double mu = 1.0;  ///< peak friction coefficient (D)
  double B = 10.0, C = 1.9, E = 0.97;
  bool loose = false;
};

/// A friction profile along one track: linear interpolation of samples.
struct FrictionMap {
  std::vector<double> d_m;  ///< strictly increasing road distance
  std::vector<double> mu;   ///< peak friction at d_m
  bool uniform = false;     ///< d_m evenly spaced (fast lookup)
  /// Uniform maps: the spacing (d_back - d_front) / (n - 1), cached by Road (0: computed
  /// per lookup, same value).
  double step_m = 0.0;
  double mu_at(double d) const noexcept {
    const std::size_t n = d_m.size();
    if (n == 0) return 0.0;
    if (!(d > d_m.front())) return mu.front();
    if (d >= d_m.back()) return mu.back();
    std::size_t i;
    if (uniform) {
      const double step =
          step_m > 0.0 ? step_m : (d_m.back() - d_m.front()) / static_cast<double>(n - 1);
      i = static_cast<std::size_t>((d - d_m.front()) / step);
      if (i >= n - 1) i = n - 2;
    } else {
      i = static_cast<std::size_t>(std::upper_bound(d_m.begin(), d_m.end(), d) - d_m.begin()) - 1;
    }
    const double s = (d - d_m[i]) / (d_m[i + 1] - d_m[i]);
    return mu[i] + s * (mu[i + 1] - mu[i]);
  }
};

class Road {
 public:
  Road() = default;
  /// Builds a road (design time; throws InputError for a bad surface name or map file).
  /// `base_dir` resolves a relative map_file.
  explicit Road(const RoadParams& p, const std::filesystem::path& base_dir = {});

  double grade_rad() const noexcept { return grade_rad_; }
  double start_m() const noexcept { return start_m_; }
  /// Friction at road distance `d_m` on `track`. Allocation-free.
  TrackPoint at(double d_m, Track track) const noexcept {
    const int k = static_cast<int>(track);
    const bool approach = d_m < start_m_;
    const Surface& s = approach ? approach_ : shape_[k];
    return {approach ? approach_.mu_peak : maps_[k].mu_at(d_m), s.B, s.C, s.E, s.loose};
  }
  const FrictionMap& map(Track track) const noexcept { return maps_[static_cast<int>(track)]; }
  const RoadParams& params() const noexcept { return params_; }
  /// FNV-1a hash of the map file (type "map"), "" for the other types.
  const std::string& map_fnv1a() const noexcept { return map_fnv1a_; }

 private:
  RoadParams params_;
  double grade_rad_ = 0.0;
  double start_m_ = 0.0;
  Surface approach_;
  Surface shape_[2];
  FrictionMap maps_[2];
  std::string map_fnv1a_;
};

/// The gravel profile of (4.1) for one seed (values at d = 0, spacing, ..., length).
/// The moving mean (MATLAB movmean with an even window: `window/2` samples before, the
/// current one and `window/2 - 1` after) always averages `window` samples: the raw series
/// is drawn with padding beyond both ends instead of shrinking the window there.
std::vector<double> gravel_profile(double mean, double stddev, double spacing_m, double length_m,
                                   int window, std::uint64_t seed);

/// Reads a "distance_m,mu_left,mu_right" CSV file (a UTF-8 byte order mark is skipped; at
/// most 64 MiB and kMaxProfileSamples rows; mu in [0, 2]). Returns the FNV-1a 64 hash of
/// the file's bytes as 16 hex digits. Throws InputError with file and line; text quoted
/// from the file is cut short and non-printable bytes are escaped (\xNN).
std::string load_friction_csv(const std::filesystem::path& file, FrictionMap& left,
                              FrictionMap& right);

}  // namespace difflock::plant
