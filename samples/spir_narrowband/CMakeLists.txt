add_executable(spir_narrowband main.cpp)
target_link_libraries(spir_narrowband PRIVATE spir_sample_common opencv_imgproc)
spir_set_warnings(spir_narrowband)
if(SPIR_BUILD_TESTS)
  # The paper's claim, end to end on the engine: zoom steadies the robot's size.
  add_test(NAME Sample.Narrowband.ZoomSteadiesTheRobot COMMAND spir_narrowband 120 --check)
endif()
