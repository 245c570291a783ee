# The live link: ROS 2 message types over Cyclone DDS (docs/live-link.md).
# The IDL under idl/ is the DDS form of the ROS 2 message definitions; idlc
# (Debian's cyclonedds-tools) turns each file into a C type at build time
# (cmake/SpirIdl.cmake).
include(SpirIdl)
spir_idl_library(spir_live_types ${CMAKE_CURRENT_SOURCE_DIR}/idl)

# The wire part (messages, DDS, the clock exchange, link settings, signals)
# under both nodes; the robot node (shaping, the simulated body) and the
# station node on it.
add_library(spir_live STATIC messages.cpp clock_sync.cpp dds.cpp wire.cpp shaper.cpp robot_node.cpp
                             signals.cpp simulated_robot.cpp station_node.cpp robot_urdf.cpp recorder.cpp
                             self_description.cpp)
spir_set_warnings(spir_live)
target_include_directories(spir_live PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_live PUBLIC spir_live_types spir_sample_replay spir_sample_input spir_sample_web
                                       nlohmann_json::nlohmann_json opencv_highgui opencv_videoio)
