# linalg: design-time CARE (LAPACK ordered Schur) and ZOH discretization; the run-time box
# QP is header-only (box_qp.hpp).
difflock_add_module(NAME linalg SOURCES care.cpp discretize.cpp DEPS LAPACK::LAPACK)
