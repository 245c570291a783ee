add_executable(spir_view main.cpp)
target_link_libraries(spir_view PRIVATE spir_sample_replay CLI11::CLI11 opencv_highgui)
spir_set_warnings(spir_view)
