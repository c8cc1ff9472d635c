difflock_add_test(NAME test_box_qp_alloc SOURCES test_box_qp_alloc.cpp
                  LIBS difflock::linalg difflock::test_support)
# Reference data: scipy's solve_continuous_are, written by gen_care_reference.py (committed).
difflock_add_test(NAME test_care SOURCES test_care.cpp
                  LIBS difflock::linalg nlohmann_json::nlohmann_json)
difflock_add_test(NAME test_discretize SOURCES test_discretize.cpp LIBS difflock::linalg)
