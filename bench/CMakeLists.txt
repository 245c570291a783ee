find_package(benchmark REQUIRED)
find_package(TBB REQUIRED)

# spir_add_benchmark(<name> sources...): a Google Benchmark program, also
# registered as a tiny CTest smoke run so it keeps compiling and running.
# Real figures: run the binary itself (see bench/README.md).
function(spir_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${SPIR_BENCH_LIBS})
  spir_set_warnings(${name})
  add_test(NAME Bench.${name}.Smoke
           COMMAND ${name} --benchmark_min_time=0.001 --benchmark_repetitions=1)
  # RUN_SERIAL: a benchmark fills both cores, and timed tests (the frame
  # source's rate) must not share the machine with it.
  set_tests_properties(Bench.${name}.Smoke PROPERTIES TIMEOUT 300 LABELS bench RUN_SERIAL TRUE
                       ENVIRONMENT "${SPIR_TEST_ENVIRONMENT}")
endfunction()

set(SPIR_BENCH_LIBS spir::engine opencv_imgproc)
spir_add_benchmark(spir_engine_bench engine/ingest_bench.cpp engine/prediction_bench.cpp)
set(SPIR_BENCH_LIBS spir::engine spir_sample_replay)
spir_add_benchmark(spir_selection_bench engine/selection_bench.cpp)

set(SPIR_BENCH_LIBS spir::raster TBB::tbb)
spir_add_benchmark(spir_raster_bench raster/render_bench.cpp)
target_compile_definitions(spir_raster_bench PRIVATE SPIR_SHARED_DATA_DIR="${SPIR_SHARED_DATA_DIR}")

set(SPIR_BENCH_LIBS spir::engine opencv_imgproc TBB::tbb)
spir_add_benchmark(spir_frame_bench engine/frame_bench.cpp)
target_compile_definitions(spir_frame_bench PRIVATE SPIR_SHARED_DATA_DIR="${SPIR_SHARED_DATA_DIR}")

# Session logs: an MCAP session against the directory format (bench/README.md).
set(SPIR_BENCH_LIBS spir::log)
spir_add_benchmark(spir_log_bench log/log_bench.cpp)
set_property(TEST Bench.spir_log_bench.Smoke APPEND PROPERTY ENVIRONMENT SPIR_BENCH_LOG_MB=8)
