difflock_add_bench(NAME bench_sim SOURCES bench_closed_loop.cpp LIBS difflock::sim)
