# sim/: the simulated world and robot -- the course, the world drawn by the
# ray caster, the robot's plant, the simulator that writes a session log, and
# the KITTI importer. Included as "sim/<name>.h" from the samples/ root.
add_library(spir_sample_sim STATIC course.cpp world.cpp simulator.cpp plant.cpp kitti.cpp)
target_include_directories(spir_sample_sim PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_sample_sim PUBLIC spir::engine spir::log yaml-cpp opencv_imgproc
                                             opencv_imgcodecs)
spir_set_warnings(spir_sample_sim)
