if(EXISTS ${PROJECT_SOURCE_DIR}/src/difflock/linalg/care.hpp)
  difflock_add_bench(NAME bench_control SOURCES bench_ecu.cpp LIBS difflock::control)
endif()
