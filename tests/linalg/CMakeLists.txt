difflock_add_test(NAME test_box_qp SOURCES test_box_qp.cpp LIBS difflock::linalg)
# The brute-force oracle instantiates the solver and the 3^n enumeration for seven sizes;
# at -O3 GCC needs minutes for this one file. -O1 keeps the test fast enough to run and the
# build within CI's budget; the solver's speed is measured by bench/linalg, not here.
set_source_files_properties(test_box_qp.cpp PROPERTIES COMPILE_OPTIONS "-O1")
difflock_add_test(NAME test_box_qp_alloc SOURCES test_box_qp_alloc.cpp
                  LIBS difflock::linalg difflock::test_support)
# Reference data: scipy's solve_continuous_are, written by gen_care_reference.py (committed).
difflock_add_test(NAME test_care SOURCES test_care.cpp
                  LIBS difflock::linalg nlohmann_json::nlohmann_json)
difflock_add_test(NAME test_discretize SOURCES test_discretize.cpp LIBS difflock::linalg)
difflock_add_test(NAME test_box_qp_invariants SOURCES test_box_qp_invariants.cpp
                  LIBS difflock::linalg)
