# The live link: ROS 2 message types over Cyclone DDS (docs/live-link.md).
# The IDL under idl/ is the DDS form of the ROS 2 message definitions; idlc
# (Debian's cyclonedds-tools) turns each file into a C type at build time.
find_package(CycloneDDS REQUIRED)
find_program(SPIR_IDLC idlc REQUIRED)

set(idl_dir ${CMAKE_CURRENT_SOURCE_DIR}/idl)
set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(GLOB_RECURSE idl_files CONFIGURE_DEPENDS ${idl_dir}/*.idl)
set(generated)
foreach(idl ${idl_files})
  file(RELATIVE_PATH relative ${idl_dir} ${idl})
  string(REGEX REPLACE "\\.idl$" "" stem ${relative})
  add_custom_command(
    OUTPUT ${out_dir}/${stem}.c ${out_dir}/${stem}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${SPIR_IDLC} -Wno-implicit-extensibility -I ${idl_dir} -b ${idl_dir} -o ${out_dir} ${idl}
    DEPENDS ${idl_files}
    COMMENT "idlc ${relative}")
  list(APPEND generated ${out_dir}/${stem}.c)
endforeach()

# The generated C types and their topic descriptors.
add_library(spir_live_types STATIC ${generated})
target_include_directories(spir_live_types SYSTEM PUBLIC ${out_dir})
target_link_libraries(spir_live_types PUBLIC CycloneDDS::ddsc)

# The wire part (messages, DDS, the clock exchange, link settings, signals)
# under both nodes; the robot node (shaping, the simulated body) and the
# station node on it.
add_library(spir_live STATIC messages.cpp clock_sync.cpp dds.cpp wire.cpp shaper.cpp robot_node.cpp
                             signals.cpp simulated_robot.cpp station_node.cpp)
spir_set_warnings(spir_live)
target_include_directories(spir_live PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_live PUBLIC spir_live_types spir_sample_replay spir_sample_input
                                       nlohmann_json::nlohmann_json opencv_highgui opencv_videoio)
