add_library(spir_raster
  src/camera.cpp
)
add_library(spir::raster ALIAS spir_raster)
set_target_properties(spir_raster PROPERTIES EXPORT_NAME raster OUTPUT_NAME spir_raster)
target_include_directories(spir_raster PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(spir_raster PUBLIC Eigen3::Eigen)
target_compile_features(spir_raster PUBLIC cxx_std_20)
spir_set_warnings(spir_raster)
