add_executable(spir_ingest main.cpp)
target_link_libraries(spir_ingest PRIVATE spir::engine opencv_imgproc)
spir_set_warnings(spir_ingest)
