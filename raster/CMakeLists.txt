find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(spir_raster
  src/camera.cpp
  src/colour.cpp
  src/compositor.cpp
  src/lines.cpp
  src/mesh.cpp
  src/resample.cpp
  src/ray_caster.cpp
  src/robot_model.cpp
)
add_library(spir::raster ALIAS spir_raster)
set_target_properties(spir_raster PROPERTIES EXPORT_NAME raster OUTPUT_NAME spir_raster)
target_include_directories(spir_raster PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(spir_raster
  PUBLIC spir::util Eigen3::Eigen opencv_core
  PRIVATE $<BUILD_INTERFACE:spir_util_parallel> embree TBB::tbb assimp::assimp urdfdom::urdfdom_model opencv_imgproc opencv_imgcodecs)
target_compile_features(spir_raster PUBLIC cxx_std_20)
spir_set_warnings(spir_raster)
