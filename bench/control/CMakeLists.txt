difflock_add_bench(NAME bench_control SOURCES bench_ecu.cpp LIBS difflock::control difflock::sim)
