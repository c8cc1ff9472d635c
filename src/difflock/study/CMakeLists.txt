# Study: tuning grids, Pareto fronts, the sweep runner and its CSV output.

# Compile the grid files of configs/grids/ in, so the built-in grids are one data file each
# and the executable needs no data directory at run time.
file(GLOB _grid_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/grids/*.toml)
list(SORT _grid_files)
set(_entries "")
foreach(f ${_grid_files})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
  get_filename_component(_stem ${f} NAME_WE)
  file(READ ${f} _text)
  string(APPEND _entries "    {\"${_stem}\", R\"difflock_grid(${_text})difflock_grid\"},\n")
endforeach()
set(_generated ${CMAKE_CURRENT_BINARY_DIR}/builtin_grids.cpp)
file(CONFIGURE OUTPUT ${_generated} CONTENT
"// Generated from configs/grids/*.toml by src/difflock/study/CMakeLists.txt. Do not edit.
#include \"difflock/study/builtin_grids.hpp\"

#include <array>

namespace difflock::study::detail {

std::span<const BuiltinGrid> builtin_grids() {
  static constexpr BuiltinGrid kGrids[] = {
${_entries}  };
  return kGrids;
}

}  // namespace difflock::study::detail
" @ONLY)

difflock_add_module(NAME study
  SOURCES pareto.cpp grid.cpp bandwidth.cpp thread_pool.cpp sweep.cpp sweep_plan.cpp study.cpp sim_run.cpp robustness.cpp whole_study.cpp ${_generated}
  DEPS difflock::common difflock::control difflock::estimation difflock::driveline difflock::plant difflock::sim difflock::trace_mat tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads)
