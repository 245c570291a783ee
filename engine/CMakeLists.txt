find_package(TBB REQUIRED)
spir_add_library(engine
  src/command.cpp
  src/config.cpp
  src/engine.cpp
  src/frame_source.cpp
  src/guide_lines.cpp
  src/hud.cpp
  src/image_cache.cpp
  src/kinematics.cpp
  src/jpeg.cpp
  src/pose.cpp
  src/pose_history.cpp
  src/prediction.cpp
  src/record_store.cpp
  src/robot_description.cpp
  src/robot_file.cpp
  src/selection.cpp
  src/zoom.cpp
)
target_link_libraries(spir_engine
  PUBLIC spir::raster Eigen3::Eigen opencv_core Threads::Threads
  PRIVATE $<BUILD_INTERFACE:spir_util_parallel> $<BUILD_INTERFACE:spir_engine_yaml> yaml-cpp libjpeg-turbo::turbojpeg opencv_imgproc TBB::tbb)

# Reading YAML with errors that name the file and the dotted key: internal to
# spir (not installed), shared by the engine's configuration files and the
# log's link scenarios.
add_library(spir_engine_yaml INTERFACE)
target_include_directories(spir_engine_yaml INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
target_link_libraries(spir_engine_yaml INTERFACE yaml-cpp)
