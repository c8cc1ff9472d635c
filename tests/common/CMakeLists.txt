difflock_add_test(NAME test_common SOURCES test_output_dir.cpp test_config.cpp
                  LIBS difflock::common)
