add_executable(spir_import_kitti main.cpp)
target_link_libraries(spir_import_kitti PRIVATE spir_sample_sim CLI11::CLI11)
spir_set_warnings(spir_import_kitti)
