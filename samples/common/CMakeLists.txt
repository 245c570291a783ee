# Shared by the samples (and the benches that replay their scenario).
add_library(spir_sample_common STATIC course.cpp world.cpp)
target_include_directories(spir_sample_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spir_sample_common PUBLIC spir::engine)
spir_set_warnings(spir_sample_common)
