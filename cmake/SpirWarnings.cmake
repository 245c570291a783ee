# spir_set_warnings(<target>): the project's warning set, applied privately so
# that consumers of the installed package never inherit it.
function(spir_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wold-style-cast)
  if(SPIR_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
