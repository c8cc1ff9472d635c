# sim/: the closed-loop runner, where plant and control meet (DESIGN.md section 1).

# Built-in scenarios: the files in configs/scenarios/ are the one source of truth; their
# text is compiled in (re-run on any change to them).
file(GLOB _scenario_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/scenarios/*.toml)
list(SORT _scenario_files)
set(DIFFLOCK_SCENARIO_ENTRIES "")
foreach(f ${_scenario_files})
  get_filename_component(_name ${f} NAME_WE)
  file(READ ${f} _text)
  string(APPEND DIFFLOCK_SCENARIO_ENTRIES
         "      {\"${_name}\", R\"difflock_toml(${_text})difflock_toml\"},\n")
endforeach()
configure_file(builtin_scenarios.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenarios.cpp @ONLY)

# The controller core is wired in when its ECU is built (control/ needs linalg/).
set(_sim_sources sim_config.cpp metrics.cpp trace.cpp runner.cpp scenario.cpp truck_world.cpp
                 simulation.cpp simulate_request.cpp faults.cpp ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenarios.cpp)
set(_sim_deps difflock::common difflock::plant nlohmann_json::nlohmann_json)
set(_sim_with_control OFF)
if(TARGET difflock_control AND EXISTS ${PROJECT_SOURCE_DIR}/src/difflock/control/ecu.hpp
   AND EXISTS ${PROJECT_SOURCE_DIR}/src/difflock/linalg/care.hpp)
  set(_sim_with_control ON)
  list(APPEND _sim_sources core_ecu.cpp)
  list(APPEND _sim_deps difflock::control difflock::estimation)
endif()
difflock_add_module(NAME sim SOURCES ${_sim_sources} DEPS ${_sim_deps})
if(_sim_with_control)
  target_compile_definitions(difflock_sim PUBLIC DIFFLOCK_SIM_WITH_CONTROL=1)
endif()

# difflock::trace_mat: the trace and metrics as a MAT v5 file (trace_mat.hpp), through Debian's
# libmatio (required: scripts/setup.sh installs libmatio-dev; found in the top CMakeLists).
# A module of its own so that only what writes trace.mat links libmatio and its HDF5.
difflock_add_module(NAME trace_mat NO_HEADERS SOURCES trace_mat.cpp
                    DEPS difflock::sim nlohmann_json::nlohmann_json)
target_link_libraries(difflock_trace_mat PRIVATE PkgConfig::MATIO)
