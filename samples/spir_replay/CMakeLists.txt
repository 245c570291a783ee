find_package(TBB REQUIRED)
add_executable(spir_replay main.cpp)
target_link_libraries(spir_replay PRIVATE spir_sample_replay CLI11::CLI11 TBB::tbb)
spir_set_warnings(spir_replay)
if(SPIR_BUILD_TESTS)
  # The command lines, end to end: a short simulated log, replayed with video.
  set(log ${CMAKE_CURRENT_BINARY_DIR}/cli_log)
  # --force: a rerun replaces the log this test wrote before.
  add_test(NAME Sample.Sim.WritesLog COMMAND spir_sim --out ${log} --duration 8 --force)
  set_tests_properties(Sample.Sim.WritesLog PROPERTIES FIXTURES_SETUP sim_log
    PASS_REGULAR_EXPRESSION "401 poses, 81 images")
  add_test(NAME Sample.Replay.WritesVideoCsvAndSummary
           COMMAND spir_replay --log ${log} --out ${CMAKE_CURRENT_BINARY_DIR}/cli_replay
                   --condition A --size 320x240 --video ${CMAKE_CURRENT_BINARY_DIR}/cli_replay/a.mp4
                   --stills 100)
  set_tests_properties(Sample.Replay.WritesVideoCsvAndSummary PROPERTIES FIXTURES_REQUIRED sim_log
    PASS_REGULAR_EXPRESSION "A +frames +241 .*outputs in .*video")
  add_test(NAME Sample.Replay.OneThread
           COMMAND spir_replay --log ${log} --out ${CMAKE_CURRENT_BINARY_DIR}/cli_one_thread
                   --condition C --size 160x120 --threads 1)
  set_tests_properties(Sample.Replay.OneThread PROPERTIES FIXTURES_REQUIRED sim_log
    PASS_REGULAR_EXPRESSION "C +frames +241 ")
  # A name from before 0.2.0 still works, with a warning naming its replacement.
  add_test(NAME Sample.Replay.OldPresetNamesStillWorkWithAWarning
           COMMAND spir_replay --log ${log} --out ${CMAKE_CURRENT_BINARY_DIR}/cli_old_preset
                   --preset ideal --size 160x120)
  set_tests_properties(Sample.Replay.OldPresetNamesStillWorkWithAWarning PROPERTIES
    FIXTURES_REQUIRED sim_log
    PASS_REGULAR_EXPRESSION "--preset ideal is deprecated and goes in 0.3.0: use --condition C --link ideal.*C +frames +241 ")
  add_test(NAME Sample.Replay.MissingLogNamesTheFile
           COMMAND spir_replay --log ${CMAKE_CURRENT_BINARY_DIR}/no_such_log
                   --out ${CMAKE_CURRENT_BINARY_DIR}/cli_none)
  set_tests_properties(Sample.Replay.MissingLogNamesTheFile PROPERTIES
    PASS_REGULAR_EXPRESSION "no_such_log/manifest.yaml: not found")
  # Out-of-range options are refused with their range, in plain numbers (a
  # range to DBL_MAX printed 300 digits).
  add_test(NAME Sample.Cli.RangesAreStatedPlainly
           COMMAND ${CMAKE_COMMAND} -E env sh -c
                   "$<TARGET_FILE:spir_sim> --out x --duration -1 2>&1; \
                    $<TARGET_FILE:spir_replay> --out x --threshold 0 2>&1; \
                    $<TARGET_FILE:spir_replay> --out x --threads 4294967295 2>&1; true")
  set_tests_properties(Sample.Cli.RangesAreStatedPlainly PROPERTIES
    PASS_REGULAR_EXPRESSION "--duration: Value -1 not in range 0\\.1.*--threshold: Value 0 not in range.*--threads: Value 4294967295 not in range 0 to 256"
    FAIL_REGULAR_EXPRESSION "[0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9]")
endif()
