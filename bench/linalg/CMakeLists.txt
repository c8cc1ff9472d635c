difflock_add_bench(NAME bench_linalg SOURCES bench_linalg.cpp
                   LIBS difflock::linalg nlohmann_json::nlohmann_json)
# Shares the box-QP problem generator with the tests and reads the CAREX data they use.
target_include_directories(bench_linalg PRIVATE ${PROJECT_SOURCE_DIR}/tests/linalg)
target_compile_definitions(bench_linalg PRIVATE DIFFLOCK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
