# spir::util, the ground floor: the rules every library above needs once
# (checks, bounded file reads and safe writes, input errors, number format,
# percentile, CSV lines, UTF-8, file extensions). It depends on nothing of
# spir's; raster, engine, log and the samples call it instead of writing
# their own.
add_library(spir_util
  src/check.cpp
  src/csv.cpp
  src/file.cpp
  src/format.cpp
  src/input_error.cpp
  src/percentile.cpp
  src/utf8.cpp
)
add_library(spir::util ALIAS spir_util)
set_target_properties(spir_util PROPERTIES EXPORT_NAME util OUTPUT_NAME spir_util)
target_include_directories(spir_util PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(spir_util PUBLIC cxx_std_20)
spir_set_warnings(spir_util)

# The parallel loops and the TSan policy for TBB: header-only, built into
# spir's own libraries and never installed (its templates name TBB, which
# stays out of every public header).
find_package(TBB REQUIRED)
add_library(spir_util_parallel INTERFACE)
target_include_directories(spir_util_parallel INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
target_link_libraries(spir_util_parallel INTERFACE TBB::tbb Threads::Threads)
