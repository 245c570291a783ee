# The fuzz targets (README.md here). With SPIR_BUILD_FUZZERS (clang) each is
# a libFuzzer binary; otherwise it links replay_main.cpp. Either way CTest
# runs it once over its seed corpus (Fuzz.NAME.Corpus), so every input that
# once crashed it, kept in the corpus, is a regression test.
set(SPIR_FUZZ_TARGETS camera_info frames_csv jpeg_ingest kitti link_scenario live_cdr
                      live_description live_messages log_reader mcap mesh report robot_description
                      questionnaires_csv state_ingest study_protocol trials_csv urdf web_client)
set(SPIR_FUZZ_TARGETS ${SPIR_FUZZ_TARGETS} PARENT_SCOPE)
foreach(name IN LISTS SPIR_FUZZ_TARGETS)
  set(target spir_fuzz_${name})
  if(SPIR_BUILD_FUZZERS)
    add_executable(${target} ${name}.cpp)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    set(replay_options -runs=0)
  else()
    add_executable(${target} ${name}.cpp replay_main.cpp)
    set(replay_options "")
  endif()
  target_link_libraries(${target} PRIVATE spir_sample_study)
  if(name MATCHES "^live_")
    target_link_libraries(${target} PRIVATE spir_live)
  endif()
  if(name MATCHES "^web_")
    target_link_libraries(${target} PRIVATE spir_sample_web)
  endif()
  spir_set_warnings(${target})
  add_test(NAME Fuzz.${name}.Corpus
           COMMAND ${target} ${replay_options} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(environment ${SPIR_TEST_ENVIRONMENT}
                  "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  set_tests_properties(Fuzz.${name}.Corpus PROPERTIES TIMEOUT 300 ENVIRONMENT "${environment}")
endforeach()
