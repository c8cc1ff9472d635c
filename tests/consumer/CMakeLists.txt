# A tiny downstream project: proves that an installed difflock is usable through
# find_package(difflock CONFIG) and the umbrella target difflock::difflock.
# Driven by run_consumer_test.cmake (CTest test "install_consumer"); not part of the main build.
cmake_minimum_required(VERSION 3.22)
project(difflock_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(difflock CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE difflock::difflock)
