add_executable(spir_report main.cpp)
target_link_libraries(spir_report PRIVATE spir_sample_study CLI11::CLI11)
spir_set_warnings(spir_report)
