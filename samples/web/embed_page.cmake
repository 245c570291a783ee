# Writes the page's HTML and script into a C++ source as two raw string
# literals (run at build time: cmake -DHTML=.. -DJS=.. -DOUT=.. -P this).
file(READ "${HTML}" html)
file(READ "${JS}" js)
foreach(text html js)
  string(FIND "${${text}}" ")spir_page\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${text} holds the literal's delimiter )spir_page\"")
  endif()
endforeach()
file(WRITE "${OUT}.tmp"
  "// Generated from samples/web/page/ by embed_page.cmake: do not edit.\n"
  "#include \"web/page.h\"\n\nnamespace spir::web {\n\n"
  "const char* const kPageHtml = R\"spir_page(${html})spir_page\";\n\n"
  "const char* const kPageJs = R\"spir_page(${js})spir_page\";\n\n"
  "}  // namespace spir::web\n")
file(RENAME "${OUT}.tmp" "${OUT}")
