difflock_add_test(NAME test_driveline SOURCES test_topology.cpp test_model.cpp test_analysis.cpp
                  LIBS difflock::driveline)

# The analyze command end to end (runs the built executable).
difflock_add_test(NAME test_analyze_cli SOURCES test_analyze_cli.cpp
                  LIBS difflock::test_support nlohmann_json::nlohmann_json)
add_dependencies(test_analyze_cli difflock_cli)

# Install into a temporary prefix and build tests/consumer against it (find_package(difflock
# CONFIG), difflock::difflock). Needs the whole project built first (cmake --install).
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} -DDIFFLOCK_BINARY_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_SOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/consumer
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/test_scratch/install_consumer
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${PROJECT_SOURCE_DIR}/tests/consumer/run_consumer_test.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS "install" TIMEOUT 300)
