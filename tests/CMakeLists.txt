# The test programs drive the libraries; a sanitizer build may compile them
# lighter (SPIR_DRIVER_FLAGS; the libraries keep the build type's level).
add_compile_options(${SPIR_DRIVER_FLAGS})
find_package(GTest REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
include(GoogleTest)

# Real data lives beside the repository (SPIR_SHARED_DATA_DIR); tests that
# need it skip, saying so, when it is absent.

add_library(spir_test_support INTERFACE)
target_include_directories(spir_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(spir_test_support INTERFACE
  SPIR_SHARED_DATA_DIR="${SPIR_SHARED_DATA_DIR}"
  SPIR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_link_libraries(spir_test_support INTERFACE GTest::gtest_main opencv_imgcodecs opencv_calib3d)

function(spir_add_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE spir_test_support ${SPIR_TEST_LIBS})
  spir_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Timing.*"
                       PROPERTIES TIMEOUT 300 ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
  # Suites named *Timing measure against the clock (a frame source's rate):
  # they run alone, since a neighbouring test process (slower still under a
  # sanitizer) on the two cores would be what they measured.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "*Timing.*"
                       PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                                  ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
endfunction()

set(SPIR_TEST_LIBS spir::util)
spir_add_test_suite(spir_util_tests
  util/check_test.cpp
  util/csv_test.cpp
  util/file_test.cpp
  util/format_test.cpp
  util/image_header_test.cpp
  util/percentile_test.cpp
)

set(SPIR_TEST_LIBS spir::raster)
spir_add_test_suite(spir_raster_tests
  raster/camera_test.cpp
  raster/colour_test.cpp
  raster/compositor_test.cpp
  raster/contact_shadow_test.cpp
  raster/lines_test.cpp
  raster/mesh_test.cpp
  raster/ray_caster_test.cpp
)

set(SPIR_TEST_LIBS spir::engine)
spir_add_test_suite(spir_engine_tests
  engine/config_test.cpp
  engine/engine_test.cpp
  engine/frame_source_test.cpp
  engine/guide_lines_test.cpp
  engine/hud_test.cpp
  engine/jpeg_test.cpp
  engine/pose_history_test.cpp
  engine/pose_test.cpp
  engine/prediction_test.cpp
  engine/record_store_test.cpp
  engine/robot_file_test.cpp
  engine/selection_test.cpp
  engine/time_test.cpp
  engine/zoom_test.cpp
)
# The JPEG tests write CMYK files, which only TurboJPEG itself can make.
target_link_libraries(spir_engine_tests PRIVATE libjpeg-turbo::turbojpeg)

set(SPIR_TEST_LIBS spir::log)
spir_add_test_suite(spir_log_tests
  log/frames_csv_test.cpp
  log/link_model_test.cpp
  log/log_player_test.cpp
  log/log_test.cpp
  log/mcap_log_test.cpp
  log/mcap_test.cpp
)

# spir's MCAP read and written by Foxglove's own npm libraries (tests/npm,
# installed by scripts/install-npm from its lock file), and a recording they
# write replayed by spir_replay.
spir_add_test_suite(spir_mcap_npm_tests log/mcap_npm_test.cpp)
target_link_libraries(spir_mcap_npm_tests PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(spir_mcap_npm_tests PRIVATE
  SPIR_NPM_DIR="${CMAKE_CURRENT_SOURCE_DIR}/npm" SPIR_REPLAY="$<TARGET_FILE:spir_replay>")
add_dependencies(spir_mcap_npm_tests spir_replay)

# The samples' own logic (simulator, importer, replay) against
# ground truth and real data. The replay tests share one simulated drive,
# written once by a CTest fixture (each test case runs as its own process).
set(SPIR_SAMPLE_TEST_LOG ${CMAKE_CURRENT_BINARY_DIR}/sample_tests_log)
add_executable(spir_sample_tests samples/kitti_test.cpp samples/plant_test.cpp
                                 samples/replay_test.cpp samples/conditions_test.cpp)
target_link_libraries(spir_sample_tests PRIVATE spir_test_support spir_sample_replay)
target_compile_definitions(spir_sample_tests PRIVATE SPIR_SAMPLE_TEST_LOG="${SPIR_SAMPLE_TEST_LOG}"
  SPIR_FAULTS_DIR="${PROJECT_SOURCE_DIR}/samples/spir_replay/faults")
spir_set_warnings(spir_sample_tests)
add_test(NAME Sample.Tests.SimulateSharedLog
         COMMAND spir_sample_tests --gtest_filter=Replay.WritesTheSharedLog)
set_tests_properties(Sample.Tests.SimulateSharedLog PROPERTIES
  FIXTURES_SETUP sample_log TIMEOUT 600 ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
gtest_discover_tests(spir_sample_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED sample_log
                                ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")

# The study harness: statistics against the paper's tables and known
# results, protocols, lap measures, modelled operators, short studies.
set(SPIR_TEST_LIBS spir_sample_study)
spir_add_test_suite(spir_study_tests study/stats_test.cpp study/study_test.cpp
                    study/line_endings_test.cpp study/questionnaire_test.cpp)
find_package(SDL2 REQUIRED)
set(SPIR_TEST_LIBS spir_sample_input SDL2::SDL2)
spir_add_test_suite(spir_sample_input_tests input/controls_test.cpp)
if(SPIR_BUILD_SAMPLES)
  # The three programs end to end on a tiny modelled study, then the report
  # in headless Chromium (skipped, saying so, without Chromium).
  set(study ${CMAKE_CURRENT_BINARY_DIR}/study_tiny)
  add_test(NAME Sample.Study.ModelledStudyEndToEnd
           COMMAND ${CMAKE_COMMAND} -E env sh -c
                   "rm -rf ${study} && $<TARGET_FILE:spir_study> --protocol ${CMAKE_CURRENT_SOURCE_DIR}/data/study_tiny.yaml --out ${study} --model-render 96x54 && \
                    $<TARGET_FILE:spir_stats> ${study} && $<TARGET_FILE:spir_report> ${study}")
  # Four whole laps: about 20 s in Release, several minutes under ASan.
  set_tests_properties(Sample.Study.ModelledStudyEndToEnd PROPERTIES FIXTURES_SETUP study_tiny
    TIMEOUT 1200 PASS_REGULAR_EXPRESSION
    "S2 order 2 B.*modelled operators.*Within-subjects ANOVA, 2 subjects x 2 conditions.*Modelled operators do not answer questionnaires.*spir_report: .*index.html, 8 figures, 4 paths drawn, 0 logs unreadable")
  add_test(NAME Report.RendersInHeadlessChromium
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/study/report_in_chromium.sh ${study}/report)
  set_tests_properties(Report.RendersInHeadlessChromium PROPERTIES FIXTURES_REQUIRED study_tiny
    TIMEOUT 300 SKIP_RETURN_CODE 77)
  # Markup in every text field the page shows stays text in Chromium's DOM.
  add_test(NAME Report.EscapesMarkupInEveryTextField
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/study/report_escapes_in_chromium.sh
                   $<TARGET_FILE:spir_report> ${study} ${CMAKE_CURRENT_BINARY_DIR}/report_escapes)
  set_tests_properties(Report.EscapesMarkupInEveryTextField PROPERTIES
    FIXTURES_REQUIRED study_tiny TIMEOUT 300 SKIP_RETURN_CODE 77
    PASS_REGULAR_EXPRESSION "PASS: every piece of markup")
  # The statistics against R's (afex, emmeans): generated studies of 3 to 20
  # subjects and 2 to 4 conditions, and the modelled study above.
  add_test(NAME RCrossCheck.GeneratedStudies
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/study/r_crosscheck.sh $<TARGET_FILE:spir_stats>
                   ${CMAKE_CURRENT_BINARY_DIR}/r_crosscheck)
  set_tests_properties(RCrossCheck.GeneratedStudies PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
    PASS_REGULAR_EXPRESSION "PASS: spir's statistics agree with R's on 8 studies")
  add_test(NAME RCrossCheck.ModelledStudy
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/study/r_crosscheck.sh $<TARGET_FILE:spir_stats>
                   ${CMAKE_CURRENT_BINARY_DIR}/r_crosscheck_modelled ${study})
  set_tests_properties(RCrossCheck.ModelledStudy PROPERTIES FIXTURES_REQUIRED study_tiny
    TIMEOUT 300 SKIP_RETURN_CODE 77
    PASS_REGULAR_EXPRESSION "PASS: spir's statistics agree with R's on 1 studies")
endif()

# spir_view under a virtual X server, driven by keys, checked by screenshots.
if(SPIR_BUILD_SAMPLES)
  find_package(X11 REQUIRED)
  add_executable(x11_screenshot support/x11_screenshot.cpp)
  target_link_libraries(x11_screenshot PRIVATE X11::X11 opencv_imgcodecs)
  spir_set_warnings(x11_screenshot)
  add_test(NAME Sample.View.DrivesUnderXvfb
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/samples/spir_view_xvfb.sh
                   $<TARGET_FILE:spir_view> $<TARGET_FILE:x11_screenshot>
                   ${CMAKE_CURRENT_BINARY_DIR}/spir_view_xvfb)
  set_tests_properties(Sample.View.DrivesUnderXvfb PROPERTIES
    TIMEOUT 200 PASS_REGULAR_EXPRESSION "PASS: spir_view" ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
  add_test(NAME Sample.Study.PersonDrivesUnderXvfb
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/samples/spir_study_xvfb.sh
                   $<TARGET_FILE:spir_study> $<TARGET_FILE:x11_screenshot>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/study_person.yaml
                   ${CMAKE_CURRENT_BINARY_DIR}/spir_study_xvfb)
  set_tests_properties(Sample.Study.PersonDrivesUnderXvfb PROPERTIES
    TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS: spir_study" ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
endif()

# Hostile options and outputs: sizes, durations and side-by-side panes over
# their budgets refused by name before anything is allocated; no display
# said, not a Qt abort; outputs never replaced without --force, never other
# files; failed writes exit non-zero.
if(SPIR_BUILD_SAMPLES)
  add_test(NAME Hostile.OptionsAndOutputs
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/samples/hostile_options.sh
                   ${PROJECT_BINARY_DIR}/samples ${CMAKE_CURRENT_BINARY_DIR}/hostile_options)
  set_tests_properties(Hostile.OptionsAndOutputs PROPERTIES TIMEOUT 300
    PASS_REGULAR_EXPRESSION "PASS: every hostile option" ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
endif()

# The soak's short run: a minute of wall time through a faulty link with
# hostile messages; memory must be flat once the (small) store has filled.
# Not under a sanitizer, whose own quarantine makes memory grow.
if(SPIR_BUILD_SAMPLES AND SPIR_SANITIZE STREQUAL "")
  add_test(NAME Soak.ShortRunHoldsMemoryFlat
           COMMAND spir_soak --wall 60 --max-records 100
                   --out ${CMAKE_CURRENT_BINARY_DIR}/soak_short.csv)
  set_tests_properties(Soak.ShortRunHoldsMemoryFlat PROPERTIES
    TIMEOUT 180 RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "spir_soak: PASS")
endif()

# The installed package from an outside project (the README's embedding promise).
add_subdirectory(package_consumer)

# The live link: wire forms, the clock exchange and the shaping; then
# spir_robot and spir_station as two processes over DDS on loopback, each
# test on its own domain (samples/live/cyclonedds-loopback.xml).
set(SPIR_TEST_LIBS spir_live)
spir_add_test_suite(spir_live_tests live/live_test.cpp)
if(SPIR_BUILD_SAMPLES)
  add_subdirectory(stock_robot)
  # A would-be participant of a secured link, one process per identity.
  add_executable(live_intruder live/intruder.cpp)
  target_link_libraries(live_intruder PRIVATE spir_live)
  spir_set_warnings(live_intruder)
  add_executable(spir_live_loopback_tests live/loopback_test.cpp)
  target_link_libraries(spir_live_loopback_tests PRIVATE spir_test_support spir_live)
  target_compile_definitions(spir_live_loopback_tests PRIVATE
    SPIR_ROBOT="$<TARGET_FILE:spir_robot>" SPIR_STATION="$<TARGET_FILE:spir_station>"
    SPIR_STOCK_ROBOT="$<TARGET_FILE:stock_robot>"
    SPIR_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/samples/live/cyclonedds-loopback.xml"
    SPIR_LIVE_KEYS="${PROJECT_SOURCE_DIR}/scripts/live-keys"
    SPIR_LIVE_INTRUDER="$<TARGET_FILE:live_intruder>"
    SPIR_NPM_DIR="${CMAKE_CURRENT_SOURCE_DIR}/npm")
  spir_set_warnings(spir_live_loopback_tests)
  add_dependencies(spir_live_loopback_tests spir_robot spir_station stock_robot live_intruder)
  gtest_discover_tests(spir_live_loopback_tests DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 180 ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
endif()

# The station in a browser (samples/web/): the protocol, the controls and the
# server in C++; then, against spir_station --serve beside spir_robot,
# Foxglove's own client library, a slow client, the token and the controls,
# and the page in headless Chromium (Node scripts in npm/web/, skipped,
# saying so, without Node.js and tests/npm's packages).
set(SPIR_TEST_LIBS spir_sample_web)
spir_add_test_suite(spir_web_tests web/web_test.cpp)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 under -fsanitize=address -O2 reports Boost.Beast's response parser
  # (the test's client) as "maybe uninitialized" inside boost::optional: a
  # false positive in the library's header, not in this code.
  target_compile_options(spir_web_tests PRIVATE -Wno-maybe-uninitialized)
endif()
if(SPIR_BUILD_SAMPLES)
  set(web_run ${CMAKE_CURRENT_SOURCE_DIR}/npm/web/run.sh)
  set(web_programs --station $<TARGET_FILE:spir_station> --robot $<TARGET_FILE:spir_robot>
                   --dds ${PROJECT_SOURCE_DIR}/samples/live/cyclonedds-loopback.xml)
  add_test(NAME Web.FoxgloveClientWatchesAndDrives COMMAND ${web_run} foxglove_client.mjs ${web_programs})
  add_test(NAME Web.TokenAndControls COMMAND ${web_run} controls.mjs ${web_programs})
  add_test(NAME Web.TlsOffLoopback COMMAND ${web_run} tls.mjs ${web_programs})
  add_test(NAME Web.SlowClientGetsNewestFramesAndMemoryStaysFlat
           COMMAND ${web_run} slow_client.mjs ${web_programs})
  add_test(NAME Web.PageDrivesTheRobotInChromium COMMAND ${web_run} page_in_chromium.mjs ${web_programs})
  set_tests_properties(Web.FoxgloveClientWatchesAndDrives Web.TokenAndControls Web.TlsOffLoopback
                       Web.SlowClientGetsNewestFramesAndMemoryStaysFlat Web.PageDrivesTheRobotInChromium
                       PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77 ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
  # The slow client's age at reading is a rate over 60 s: run beside the
  # live-link tests on two cores its slope measured their load (0.214 s per s
  # against 0.081 alone, where a server-side queue would give about 1), so it
  # runs alone.
  set_tests_properties(Web.SlowClientGetsNewestFramesAndMemoryStaysFlat PROPERTIES RUN_SERIAL TRUE)
endif()
