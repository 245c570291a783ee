# spir::util, the ground floor: the rules every library above needs once
# (checks, bounded file reads and safe writes, input errors, number format,
# percentile, CSV lines, UTF-8, file extensions, image headers against a
# pixel budget). It depends on nothing of
# spir's; raster, engine, log and the samples call it instead of writing
# their own.
spir_add_library(util
  src/check.cpp
  src/csv.cpp
  src/file.cpp
  src/format.cpp
  src/image_header.cpp
  src/input_error.cpp
  src/percentile.cpp
  src/utf8.cpp
)

# The parallel loops and the TSan policy for TBB: header-only, built into
# spir's own libraries and never installed (its templates name TBB, which
# stays out of every public header).
find_package(TBB REQUIRED)
add_library(spir_util_parallel INTERFACE)
target_include_directories(spir_util_parallel INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
target_link_libraries(spir_util_parallel INTERFACE TBB::tbb Threads::Threads)
