# Shared by the samples, their tests and the benches that replay their
# scenario: the course, the world, the simulator, the log format and the replay.
add_library(spir_sample_common STATIC course.cpp world.cpp log.cpp simulator.cpp)
target_include_directories(spir_sample_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spir_sample_common PUBLIC spir::engine yaml-cpp opencv_imgproc)
spir_set_warnings(spir_sample_common)
