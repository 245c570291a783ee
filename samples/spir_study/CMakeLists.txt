add_executable(spir_study main.cpp person.cpp)
target_link_libraries(spir_study PRIVATE spir_sample_input CLI11::CLI11 opencv_highgui)
spir_set_warnings(spir_study)
