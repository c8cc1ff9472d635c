difflock_add_test(NAME test_common SOURCES test_output_dir.cpp LIBS difflock::common)
