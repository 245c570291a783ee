add_executable(spir_replay main.cpp)
target_link_libraries(spir_replay PRIVATE spir_sample_common CLI11::CLI11)
spir_set_warnings(spir_replay)
