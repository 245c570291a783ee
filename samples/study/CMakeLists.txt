# The study harness behind spir_study, spir_stats and spir_report: protocols,
# trials, modelled operators, the lap measures, the statistics and the report.
find_package(Boost 1.74 REQUIRED)  # Boost.Math's distributions (header-only)
add_library(spir_study_common STATIC protocol.cpp lap.cpp trial.cpp operator_model.cpp study.cpp
                                     stats.cpp analysis.cpp report.cpp controls.cpp)
target_include_directories(spir_study_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spir_study_common PUBLIC spir_sample_common Boost::headers)
spir_set_warnings(spir_study_common)

# A person's joystick, wheel or game controller through SDL2 (its joystick
# subsystem only), for spir_study and its tests.
find_package(SDL2 REQUIRED)
add_library(spir_study_input STATIC joystick.cpp)
target_link_libraries(spir_study_input PUBLIC spir_study_common PRIVATE SDL2::SDL2)
spir_set_warnings(spir_study_input)
