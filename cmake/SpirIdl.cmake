# spir_idl_library(TARGET IDL_DIR): a static library of the C types and topic
# descriptors that idlc (Debian's cyclonedds-tools) generates from every .idl
# file under IDL_DIR, at build time; the generated headers are on its
# include path as <relative path>.h. The live link (samples/live/idl) and the
# stock-robot emulator (tests/stock_robot/idl) each have their own.
function(spir_idl_library target idl_dir)
  find_package(CycloneDDS REQUIRED)
  find_program(SPIR_IDLC idlc REQUIRED)
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/${target}_generated)
  file(GLOB_RECURSE idl_files CONFIGURE_DEPENDS ${idl_dir}/*.idl)
  set(generated)
  foreach(idl ${idl_files})
    file(RELATIVE_PATH relative ${idl_dir} ${idl})
    string(REGEX REPLACE "\\.idl$" "" stem ${relative})
    add_custom_command(
      OUTPUT ${out_dir}/${stem}.c ${out_dir}/${stem}.h
      COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
      COMMAND ${SPIR_IDLC} -Wno-implicit-extensibility -I ${idl_dir} -b ${idl_dir} -o ${out_dir}
              ${idl}
      DEPENDS ${idl_files}
      COMMENT "idlc ${relative} (${target})")
    list(APPEND generated ${out_dir}/${stem}.c)
  endforeach()
  add_library(${target} STATIC ${generated})
  target_include_directories(${target} SYSTEM PUBLIC ${out_dir})
  target_link_libraries(${target} PUBLIC CycloneDDS::ddsc)
endfunction()
