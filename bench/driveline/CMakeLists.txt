difflock_add_bench(NAME bench_driveline SOURCES bench_model.cpp LIBS difflock::driveline)
