find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

spir_add_library(raster
  src/camera.cpp
  src/colour.cpp
  src/compositor.cpp
  src/contact_shadow.cpp
  src/lines.cpp
  src/mesh.cpp
  src/resample.cpp
  src/ray_caster.cpp
  src/robot_model.cpp
)
target_link_libraries(spir_raster
  PUBLIC spir::util Eigen3::Eigen opencv_core
  PRIVATE $<BUILD_INTERFACE:spir_util_parallel> embree TBB::tbb assimp::assimp urdfdom::urdfdom_model opencv_imgproc opencv_imgcodecs)
