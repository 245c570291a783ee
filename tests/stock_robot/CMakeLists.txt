# The stock-robot emulator: a ROS 2 robot as it appears on Cyclone DDS, from
# its own IDL (idl/, written from the ROS 2 message definitions in the layout
# rosidl_generator_dds_idl writes) and Cyclone's C API. It links nothing of
# spir's, so that the station is tested against what is not its own.
include(SpirIdl)
spir_idl_library(stock_robot_types ${CMAKE_CURRENT_SOURCE_DIR}/idl)
add_executable(stock_robot stock_robot.cpp)
target_link_libraries(stock_robot PRIVATE stock_robot_types opencv_imgcodecs opencv_imgproc)
