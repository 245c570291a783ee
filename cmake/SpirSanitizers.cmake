# spir_enable_sanitizers(<list>): instrument every target of the build.
# Accepted: "", address, undefined, "address,undefined", thread.
function(spir_enable_sanitizers sanitizers)
  if(sanitizers STREQUAL "")
    return()
  endif()
  string(REPLACE "," ";" items "${sanitizers}")
  foreach(item IN LISTS items)
    if(NOT item MATCHES "^(address|undefined|thread)$")
      message(FATAL_ERROR "SPIR_SANITIZE: unknown sanitizer '${item}' "
                          "(use address, undefined, address,undefined or thread)")
    endif()
  endforeach()
  if("thread" IN_LIST items AND ("address" IN_LIST items))
    message(FATAL_ERROR "SPIR_SANITIZE: thread cannot be combined with address")
  endif()
  # -g1: line tables only, which is all a sanitizer's stack trace reads; full
  # debug info doubled the compile time of the samples' mains.
  set(flags -fsanitize=${sanitizers} -fno-omit-frame-pointer -g1)
  if("undefined" IN_LIST items)
    list(APPEND flags -fno-sanitize-recover=undefined)
  endif()
  if("thread" IN_LIST items AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Boost.Asio's handler completion uses std::atomic_thread_fence, which
    # GCC warns TSan does not model (-Wtsan). The web server hands work across
    # threads only through asio::post, whose scheduler mutex TSan does see.
    list(APPEND flags -Wno-tsan)
  endif()
  add_compile_options(${flags})
  add_link_options(-fsanitize=${sanitizers})
  # Run-time options for every CTest test: one variable, since a list does not
  # survive gtest_discover_tests' PROPERTIES. UBSan is fatal anyway through
  # -fno-sanitize-recover; this only adds stack traces.
  if("thread" IN_LIST items)
    set(environment
        "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=${CMAKE_CURRENT_FUNCTION_LIST_DIR}/tsan.supp")
  else()
    set(environment "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  endif()
  set(SPIR_TEST_ENVIRONMENT "${environment}" PARENT_SCOPE)
  message(STATUS "spir: sanitizers enabled: ${sanitizers}")
endfunction()
