add_executable(spir_narrowband main.cpp)
target_link_libraries(spir_narrowband PRIVATE spir_sample_common opencv_imgproc opencv_imgcodecs)
spir_set_warnings(spir_narrowband)
if(SPIR_BUILD_TESTS)
  # The paper's claim, end to end on the engine: zoom steadies the robot's size.
  add_test(NAME Sample.Narrowband.ZoomSteadiesTheRobot COMMAND spir_narrowband 120 --check)
  # The rendered path: world frames over the link into an Engine per condition.
  add_test(NAME Sample.Narrowband.RendersStills
           COMMAND spir_narrowband 40 --stills ${CMAKE_CURRENT_BINARY_DIR}/stills)
  set_tests_properties(Sample.Narrowband.RendersStills PROPERTIES
    PASS_REGULAR_EXPRESSION "stills: [1-9][0-9]* camera frames rendered")
endif()
