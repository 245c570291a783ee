add_executable(spir_soak main.cpp)
target_link_libraries(spir_soak PRIVATE spir_sample_replay CLI11::CLI11)
spir_set_warnings(spir_soak)
