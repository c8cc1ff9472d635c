#pragma once
// Driveline topology: a tree of differentials between the engine/transmission output and
// the driven wheels, the open/locked state of each differential, and the kinematic
// constraints (thesis (2.6)/(2.7)) in "shaft coordinates". Design time only (may throw).
//
// Tree. The root is the transmission output shaft. Inner nodes are differentials (name,
// gear ratio N > 0). Each differential has exactly two outputs, "a" and "b"; an output is
// either another differential (the output shaft IS that differential's input shaft) or a
// driven wheel (the output shaft IS the wheel's shaft). A tree with D differentials drives
// D + 1 wheels.
//
// Indices. Differentials are stored in pre-order from the root differential (index 0):
// a differential, then its "a" subtree, then its "b" subtree. For the 6x4 that is
// ia = 0, iw_front = 1, iw_rear = 2. Wheels are 0-based here (`wheel` w is the 1-based
// wheel number w + 1 of DESIGN.md section 6).
//
// Shafts. Shaft 0 is the root (transmission output). Differential d's outputs are shafts
// 1 + 2d ("a") and 2 + 2d ("b"), so n_shafts = 1 + 2D. A shaft's speed is in rad/s.
//   6x4: 0 root = ia input; 1 ia.a = iw_front input; 2 ia.b = iw_rear input;
//        3 wheel 1 (FL), 4 wheel 2 (FR), 5 wheel 3 (RL), 6 wheel 4 (RR).
//
// Built-in layouts (name: differentials in pre-order; wheel numbers 1-based):
//   "4x2": iw (N 3.42) -> wheels 1 (left), 2 (right).
//   "6x4": ia (N 1.0) -> iw_front (3.42) -> 1 FL, 2 FR; iw_rear (3.42) -> 3 RL, 4 RR.
//          The thesis truck (DESIGN.md 3.1: through-drive tandem, Meritor RT46-160).
//   "6x6": tc (N 1.0) -> a: iw_steer (3.42) -> 5 steer-left, 6 steer-right;
//                        b: ia (1.0) -> iw_front -> 1, 2; iw_rear -> 3, 4.
//   "8x8": tc (N 1.0) -> a: ia_steer (1.0) -> iw_steer1 (3.42) -> 5, 6;
//                                             iw_steer2 (3.42) -> 7, 8;
//                        b: ia (1.0) -> iw_front -> 1, 2; iw_rear -> 3, 4.
//   The driven tandem keeps the 6x4's names and wheels 1..4 in every layout, so the
//   controller (written for wheels 1..4) and traces stay comparable; the added steer-side
//   wheels continue the numbering axle by axle, front to back, left before right.
//   Assumptions (no thesis source): transfer-case ratio 1.0 (a torque-splitting transfer
//   case whose reduction is lumped into the gearbox), steer-axle IW ratio equal to the
//   tandem's 3.42 so all wheels roll at the same speed when the axle speeds agree;
//   intermediate shaft inertia 0.6 kg m^2 (DESIGN.md 3.1, Chrono Kraz differential box).
//
// Layout file (TOML, the module's table [driveline]):
//   [driveline]
//   layout = "6x4"              # a built-in layout, OR a custom tree:
//   root = "ia"                 # name of the differential on the transmission output
//   [driveline.differentials.ia]
//   ratio = 1.0                 # N > 0
//   input_inertia_kgm2 = 0.6    # > 0, optional (plant only; ignored for the root)
//   out_a = "iw_front"          # a differential name, or "wheelN" (N = 1..D+1)
//   out_b = "iw_rear"
//   ...
// Bad input (unknown layout, N <= 0, inertia <= 0, a missing output, a differential used
// twice or unreachable from the root (cycles), a wheel number missing/duplicated, unknown
// keys) throws difflock::InputError with file, line and key. Duplicate names are duplicate
// TOML keys, which the TOML parser already rejects with its line.

#include <Eigen/Dense>
#include <array>
#include <bitset>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/common/error.hpp"

namespace difflock::driveline {

/// Upper bound on differentials in one tree (LockSet is a fixed-size bitset so that the
/// plant's run-time step can copy it without allocating).
inline constexpr std::size_t kMaxDifferentials = 16;

/// Default intermediate-shaft inertia of a built-in layout (DESIGN.md 3.1, plant only).
inline constexpr double kDefaultShaftInertia_kgm2 = 0.6;
/// Default ratios of the built-in layouts (DESIGN.md 3.1; transfer case: assumption).
inline constexpr double kDefaultRatioIA = 1.0;
inline constexpr double kDefaultRatioIW = 3.42;
inline constexpr double kDefaultRatioTC = 1.0;

/// One output of a differential: another differential or a driven wheel.
struct Output {
  enum class Kind { differential, wheel };
  Kind kind = Kind::wheel;
  int index = 0;  ///< differential index, or 0-based wheel index
};

/// A differential of a (validated) tree.
struct Differential {
  std::string name;
  double ratio = 1.0;  ///< N: input speed = N * (mean of output speeds) when open
  double input_inertia_kgm2 = kDefaultShaftInertia_kgm2;  ///< plant only; root: unused
  std::array<Output, 2> out{};                            ///< [0] = "a", [1] = "b"
  int parent = -1;       ///< parent differential index, -1 for the root
  int parent_side = -1;  ///< which output of the parent feeds this one (0 a, 1 b)
};

/// Specification of one differential before validation (children by name).
struct DifferentialSpec {
  std::string name;
  double ratio = 1.0;
  double input_inertia_kgm2 = kDefaultShaftInertia_kgm2;
  std::array<std::string, 2> out;          ///< differential name or "wheelN" (1-based)
  InputLocation where;                     ///< for messages: the differential's table
  std::array<InputLocation, 2> where_out;  ///< for messages: out_a / out_b
};

/// A validated driveline tree. Immutable after construction.
class Topology {
 public:
  /// Builds and validates a tree. `name` is a label (layout name or file). Throws
  /// InputError at the offending spec's location on any malformed tree.
  Topology(std::string name, std::string_view root, const std::vector<DifferentialSpec>& specs,
           const InputLocation& root_where = {});

  const std::string& name() const noexcept { return name_; }
  int n_differentials() const noexcept { return static_cast<int>(diffs_.size()); }
  int n_wheels() const noexcept { return n_differentials() + 1; }
  int n_shafts() const noexcept { return 1 + 2 * n_differentials(); }

  const Differential& differential(int d) const { return diffs_.at(static_cast<std::size_t>(d)); }
  const std::vector<Differential>& differentials() const noexcept { return diffs_; }
  /// Index of the differential called `name`, if any.
  std::optional<int> find(std::string_view name) const;
  std::vector<std::string> differential_names() const;

  /// Shaft indices (see the header comment).
  static constexpr int root_shaft() noexcept { return 0; }
  int input_shaft(int d) const;
  static constexpr int output_shaft(int d, int side) noexcept { return 1 + 2 * d + side; }
  int wheel_shaft(int wheel) const { return wheel_shaft_.at(static_cast<std::size_t>(wheel)); }
  /// The differential whose output drives `wheel` and which side it is on.
  std::pair<int, int> wheel_parent(int wheel) const;

  /// 0-based wheels below output `side` of differential d, ascending.
  std::vector<int> branch_wheels(int d, int side) const;
  /// Human-readable shaft label: "root", "wheel3", "ia.a=iw_front.in".
  std::string shaft_label(int shaft) const;

 private:
  std::string name_;
  std::vector<Differential> diffs_;
  std::vector<int> wheel_shaft_;
};

/// Names of the built-in layouts: "4x2", "6x4", "6x6", "8x8".
std::vector<std::string> builtin_layout_names();
/// A built-in layout. Throws InputError (with `where`, key "layout") for an unknown name.
Topology builtin_layout(std::string_view name, const InputLocation& where = {});

/// Reads the [driveline] table (a `layout` name or a custom tree, see the header
/// comment). An absent table gives the 6x4. Calls finish() on the table unless `finish`
/// is false (for a caller that reads more keys of the same table, e.g. locks_from_config).
Topology from_config(const ConfigTable& driveline_table, bool finish = true);
/// Writes the fully explicit tree of `topo` (root + differentials) into `table`; from_config
/// reads it back to the same tree.
void to_config(const Topology& topo, toml::table& table);
/// A layout given on the command line: a built-in name or a TOML file with [driveline].
Topology load_layout(std::string_view name_or_file);

/// Open/locked state of each differential (bit d set = differential d locked).
class LockSet {
 public:
  LockSet() = default;
  static LockSet none() { return {}; }
  static LockSet all(const Topology& topo);

  bool locked(int d) const { return bits_.test(static_cast<std::size_t>(d)); }
  void set(int d, bool is_locked = true) { bits_.set(static_cast<std::size_t>(d), is_locked); }
  int count() const noexcept { return static_cast<int>(bits_.count()); }
  bool operator==(const LockSet&) const = default;
  const std::bitset<kMaxDifferentials>& bits() const noexcept { return bits_; }

 private:
  std::bitset<kMaxDifferentials> bits_;
};

/// Parses "none", "all" or a comma-separated list of differential names ("ia,iw_rear").
/// Throws InputError at `where` for an unknown or repeated name (with a "did you mean").
LockSet parse_locks(const Topology& topo, std::string_view list,
                    const InputLocation& where = {"command line", 0, "--locks"});
/// A lock set from a config key holding a string ("none", "all", "ia,iw_rear"); `fallback`
/// when the key is absent. Throws InputError at the key's file/line for a non-string or an
/// unknown or repeated differential name.
LockSet locks_from_config(const Topology& topo, const ConfigTable& table, std::string_view key,
                          const LockSet& fallback = {});

/// Comma-separated names of the locked differentials ("none" when nothing is locked).
std::string format_locks(const Topology& topo, const LockSet& locks);

/// Kinematic constraints C omega = 0 on the n_shafts shaft speeds (thesis (2.6)/(2.7)).
/// Rows in differential order; an open differential gives one row
///   omega_in - N (omega_a + omega_b) / 2 = 0,
/// a locked one two rows
///   omega_in - N omega_a = 0,   omega_a - omega_b = 0.
/// Size (D + #locked) x (1 + 2D); full row rank; null space dimension n_wheels - #locked.
Eigen::MatrixXd constraint_matrix(const Topology& topo, const LockSet& locks);

/// Shaft speeds from wheel speeds with every differential's open relation (2.6):
/// omega_shaft = P omega_wheels, P is n_shafts x n_wheels. With locks, wheel speeds must in
/// addition satisfy the lock rows; then C P omega_wheels = 0 holds.
Eigen::MatrixXd shafts_from_wheels(const Topology& topo);

/// An orthonormal basis S (n_shafts x (n_wheels - #locked)) of null(C): every shaft-speed
/// vector satisfying the constraints is S z. Computed by SVD of C.
Eigen::MatrixXd constraint_null_basis(const Topology& topo, const LockSet& locks);

/// Orthonormal basis of the null space of any matrix (SVD, relative rank tolerance
/// kNullSpaceTolerance * largest singular value).
inline constexpr double kNullSpaceTolerance = 1e-10;
Eigen::MatrixXd null_space(const Eigen::MatrixXd& a);

}  // namespace difflock::driveline
