# linalg: design-time CARE (LAPACK ordered Schur), ZOH discretization and eigenvalues
# (LAPACK); the run-time box QP is header-only (box_qp.hpp).
difflock_add_module(NAME linalg SOURCES care.cpp discretize.cpp spectrum.cpp DEPS LAPACK::LAPACK)
