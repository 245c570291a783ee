# The live link: ROS 2 message types over Cyclone DDS (docs/live-link.md).
# The IDL under idl/ is the DDS form of the ROS 2 message definitions; idlc
# (Debian's cyclonedds-tools) turns each file into a C type at build time
# (cmake/SpirIdl.cmake).
include(SpirIdl)
spir_idl_library(spir_live_types ${CMAKE_CURRENT_SOURCE_DIR}/idl)

# The wire part (messages, DDS, the clock exchange, link settings)
# under both nodes; the robot node (shaping, the simulated body) and the
# station node on it.
add_library(spir_live STATIC messages.cpp clock_sync.cpp dds.cpp wire.cpp shaper.cpp robot_node.cpp
                             simulated_robot.cpp station_node.cpp robot_urdf.cpp recorder.cpp
                             self_description.cpp)
spir_set_warnings(spir_live)
# Cyclone DDS's security plugins (Debian's libddsc0debian puts them in a
# folder of their own); spir_robot and spir_station load them for --security.
find_path(SPIR_DDS_SECURITY_PLUGIN_DIR libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
                /usr/local/lib
          DOC "folder of Cyclone DDS's libdds_security_*.so")
if(NOT SPIR_DDS_SECURITY_PLUGIN_DIR)
  message(WARNING "Cyclone DDS's security plugins not found: --security will say so at run time")
  set(SPIR_DDS_SECURITY_PLUGIN_DIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian")
endif()
set_source_files_properties(dds.cpp PROPERTIES COMPILE_DEFINITIONS
                            SPIR_DDS_SECURITY_PLUGIN_DIR="${SPIR_DDS_SECURITY_PLUGIN_DIR}")
target_include_directories(spir_live PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_live PUBLIC spir_live_types spir_sample_replay spir_sample_input spir_sample_web
                                       nlohmann_json::nlohmann_json opencv_highgui opencv_videoio)
