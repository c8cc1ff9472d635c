difflock_add_bench(NAME bench_plant SOURCES bench_plant.cpp LIBS difflock::plant)
