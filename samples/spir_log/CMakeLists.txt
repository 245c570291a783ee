# The program is spir_log; its target has another name, spir_log being the
# library's.
add_executable(spir_log_tool main.cpp)
set_target_properties(spir_log_tool PROPERTIES OUTPUT_NAME spir_log)
target_link_libraries(spir_log_tool PRIVATE spir::log CLI11::CLI11)
spir_set_warnings(spir_log_tool)
if(SPIR_BUILD_TESTS)
  # A simulated drive written as MCAP, converted to a directory and back, and
  # replayed from the MCAP: the same frames as from the directory.
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/cli)
  add_test(NAME Sample.Log.ConvertsBothWaysAndReplays
           COMMAND sh -c "rm -rf ${dir} && mkdir -p ${dir} && \
$<TARGET_FILE:spir_sim> --out ${dir}/drive.mcap --duration 4 && \
$<TARGET_FILE:spir_log_tool> convert ${dir}/drive.mcap ${dir}/drive && \
$<TARGET_FILE:spir_log_tool> convert ${dir}/drive ${dir}/again.mcap --compression lz4 && \
$<TARGET_FILE:spir_log_tool> info ${dir}/again.mcap && \
$<TARGET_FILE:spir_replay> --log ${dir}/again.mcap --out ${dir}/replay --size 160x120 --condition C --frames-mcap && \
$<TARGET_FILE:spir_log_tool> info ${dir}/replay/frames.mcap")
  set_tests_properties(Sample.Log.ConvertsBothWaysAndReplays PROPERTIES
    PASS_REGULAR_EXPRESSION "drive.mcap -> .*drive: 201 poses, 41 images.*again.mcap: 201 poses, 41 images.*/spir/pose +spir/pose +201.*C +frames +121 .*/spir/frame +spir/frame +121")
  add_test(NAME Sample.Log.ABrokenMcapNamesTheOffset
           COMMAND sh -c "printf 'not an mcap file, just some text' > ${dir}_bad.mcap && \
$<TARGET_FILE:spir_log_tool> info ${dir}_bad.mcap")
  set_tests_properties(Sample.Log.ABrokenMcapNamesTheOffset PROPERTIES
    PASS_REGULAR_EXPRESSION "spir_log: .*_bad.mcap: offset 0 \\(magic\\): not an MCAP file")
endif()
