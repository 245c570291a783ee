# Shared by the samples, their tests and the benches that replay their
# scenario: the course, the world, the simulator, the log format and the replay.
add_library(spir_sample_common STATIC course.cpp world.cpp simulator.cpp plant.cpp kitti.cpp
                                      replay.cpp front_view.cpp soak.cpp paper_views.cpp)
target_include_directories(spir_sample_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spir_sample_common PUBLIC spir::engine spir::log yaml-cpp nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs opencv_videoio)
spir_set_warnings(spir_sample_common)
