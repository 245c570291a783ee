# CTest driver: install the build tree into a temporary prefix, then configure,
# build and run an outside project that does find_package(spir CONFIG).
# Inputs: BUILD_DIR, WORK_DIR, PROJECT_DIR, GENERATOR, CXX, LINK_FLAGS.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
if(NOT EXISTS "${prefix}/lib/cmake/spir/spirConfig.cmake")
  message(FATAL_ERROR "install did not produce lib/cmake/spir/spirConfig.cmake")
endif()
run(${CMAKE_COMMAND} -S "${PROJECT_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${prefix}
    "-DCMAKE_EXE_LINKER_FLAGS=${LINK_FLAGS}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/spir_consumer")
if(NOT last_output MATCHES "spir consumer: record 1 at x=0.550, frame with [1-9][0-9]* robot pixels")
  message(FATAL_ERROR "unexpected consumer output: ${last_output}")
endif()
if(NOT last_output MATCHES "log of 51 states and 1 image replayed, 1 record")
  message(FATAL_ERROR "the consumer's log round trip failed: ${last_output}")
endif()
if(NOT EXISTS "${prefix}/include/spir/log/log.h")
  message(FATAL_ERROR "install did not put spir/log/log.h under include/")
endif()
message(STATUS "${last_output}")
