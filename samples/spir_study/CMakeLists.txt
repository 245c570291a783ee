add_executable(spir_study main.cpp)
target_link_libraries(spir_study PRIVATE spir_study_common CLI11::CLI11)
spir_set_warnings(spir_study)
