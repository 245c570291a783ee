# The station in a browser (spir_station --serve): the Foxglove WebSocket
# protocol and the station's own page on Boost.Beast (docs/browser.md).
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)

set(page ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cpp)
add_custom_command(
  OUTPUT ${page}
  COMMAND ${CMAKE_COMMAND} -DHTML=${CMAKE_CURRENT_SOURCE_DIR}/page/index.html
          -DJS=${CMAKE_CURRENT_SOURCE_DIR}/page/page.js -DOUT=${page}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS page/index.html page/page.js embed_page.cmake
  COMMENT "Embedding the station's page")

add_library(spir_sample_web STATIC foxglove_ws.cpp controls.cpp server.cpp station_server.cpp ${page})
spir_set_warnings(spir_sample_web)
target_include_directories(spir_sample_web PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_sample_web PUBLIC spir::log spir::engine spir_sample_replay nlohmann_json::nlohmann_json
                                             PRIVATE Boost::headers OpenSSL::SSL OpenSSL::Crypto Threads::Threads)
