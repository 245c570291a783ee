# input/: a person's controls -- keys, and a joystick, wheel or game
# controller through SDL2 (its joystick subsystem only) mapped as a study
# protocol says; for spir_study, spir_station and their tests.
find_package(SDL2 REQUIRED)
add_library(spir_sample_input STATIC controls.cpp joystick.cpp)
target_include_directories(spir_sample_input PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_sample_input PUBLIC spir_sample_study PRIVATE SDL2::SDL2)
spir_set_warnings(spir_sample_input)
