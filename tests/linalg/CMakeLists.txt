difflock_add_test(NAME test_box_qp SOURCES test_box_qp.cpp LIBS difflock::linalg)
# The test instantiates the solver for seven sizes; at -O3 GCC needs minutes for this one
# file. -O1 keeps it fast to build and to run; the solver's speed is measured by
# bench/linalg, not here. (A different -O than the precompiled header's: no PCH for it.)
set_source_files_properties(test_box_qp.cpp PROPERTIES COMPILE_OPTIONS "-O1"
                            SKIP_PRECOMPILE_HEADERS ON)
difflock_add_test(NAME test_box_qp_alloc SOURCES test_box_qp_alloc.cpp
                  LIBS difflock::linalg difflock::test_support)
# Reference data: scipy's solve_continuous_are, written by gen_care_reference.py (committed).
difflock_add_test(NAME test_care SOURCES test_care.cpp
                  LIBS difflock::linalg nlohmann_json::nlohmann_json)
difflock_add_test(NAME test_discretize SOURCES test_discretize.cpp LIBS difflock::linalg)
difflock_add_test(NAME test_spectrum SOURCES test_spectrum.cpp LIBS difflock::linalg)
difflock_add_test(NAME test_box_qp_invariants SOURCES test_box_qp_invariants.cpp
                  LIBS difflock::linalg)
# FactoredBoxQp: brute force (N = 6, 8), dense KKT and the refactor policy (N = 15).
difflock_add_test(NAME test_factored_box_qp SOURCES test_factored_box_qp.cpp LIBS difflock::linalg)
