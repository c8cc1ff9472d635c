# The host side of the processor-in-the-loop replay (scripts/embedded.sh): the recorder that
# runs a closed loop with the simulator's ECU logged tick by tick and writes the calibration
# as C++ for the target image. Part of the main build (it needs the simulator); the replay
# programs themselves are the separate project in embedded/ (built for the target and, with
# -ffp-contract=off, for the host).
add_executable(difflock_pil_record pil_record.cpp)
set_target_properties(difflock_pil_record PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_include_directories(difflock_pil_record PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(difflock_pil_record PRIVATE difflock::sim difflock::calibration)
difflock_warnings(difflock_pil_record)
