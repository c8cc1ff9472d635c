# difflock::test_support: helpers every test folder may link (see the headers under
# difflock/test/). Added first in tests/CMakeLists.txt so the target exists for the others.
add_library(difflock_test_support STATIC alloc_counter.cpp cli_runner.cpp)
add_library(difflock::test_support ALIAS difflock_test_support)
target_include_directories(difflock_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(difflock_test_support PUBLIC Eigen3::Eigen)
target_compile_features(difflock_test_support PUBLIC cxx_std_20)
target_compile_definitions(difflock_test_support PRIVATE DIFFLOCK_BINARY_DIR="${PROJECT_BINARY_DIR}")
difflock_warnings(difflock_test_support)

difflock_add_test(NAME test_support SOURCES test_alloc_counter.cpp
                  LIBS difflock::test_support)
