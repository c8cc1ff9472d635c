# End-to-end input validation through the real `difflock` binary (issue 7 item 1): every
# kind of bad input exits with status 2, one message naming file, line and key, and
# leaves no output behind.
difflock_add_test(NAME test_cli_bad_input SOURCES test_bad_input.cpp LIBS difflock::test_support)
add_dependencies(test_cli_bad_input difflock_cli)

# Output safety (issue 12): difflock replaces only what difflock wrote; refused --out paths
# exit 2 before any work and leave every pre-existing file as it was.
difflock_add_test(NAME test_cli_output_safety SOURCES test_output_safety.cpp
                  LIBS difflock::test_support nlohmann_json::nlohmann_json)
add_dependencies(test_cli_output_safety difflock_cli)

# The corpus of bad invocations (issue 12): >= 60 rows, each refused with status 2, one
# line naming the key or file, nothing written; plus the map hash and sweep --set checks.
difflock_add_test(NAME test_cli_bad_input_corpus SOURCES test_bad_input_corpus.cpp
                  LIBS difflock::test_support)
add_dependencies(test_cli_bad_input_corpus difflock_cli)
