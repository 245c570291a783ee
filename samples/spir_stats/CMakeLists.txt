add_executable(spir_stats main.cpp)
target_link_libraries(spir_stats PRIVATE spir_sample_study CLI11::CLI11)
spir_set_warnings(spir_stats)
