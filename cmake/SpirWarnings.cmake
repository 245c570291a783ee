# spir_set_warnings(<target>): the project's warning set, applied privately so
# that consumers of the installed package never inherit it.
function(spir_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wold-style-cast)
  if(SPIR_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# spir_add_library(<name> <sources>...): one of spir's installed libraries,
# spir_<name> with the alias spir::<name> (its name in the installed
# package), public headers under <folder>/include, C++20 and the warnings.
function(spir_add_library name)
  add_library(spir_${name} ${ARGN})
  add_library(spir::${name} ALIAS spir_${name})
  set_target_properties(spir_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME spir_${name})
  target_include_directories(spir_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(spir_${name} PUBLIC cxx_std_20)
  spir_set_warnings(spir_${name})
endfunction()
