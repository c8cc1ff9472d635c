#pragma once
// The grid files of configs/grids/, compiled in (generated at configure time by
// src/difflock/study/CMakeLists.txt). Internal: use builtin_grid() from grid.hpp.

#include <span>
#include <string_view>

namespace difflock::study::detail {

struct BuiltinGrid {
  std::string_view name;  ///< file stem, e.g. "thesis_lqr"
  std::string_view text;  ///< the TOML text
};

std::span<const BuiltinGrid> builtin_grids();

}  // namespace difflock::study::detail
