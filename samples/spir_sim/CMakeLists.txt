add_executable(spir_sim main.cpp)
target_link_libraries(spir_sim PRIVATE spir_sample_replay CLI11::CLI11 opencv_imgcodecs)
spir_set_warnings(spir_sim)
