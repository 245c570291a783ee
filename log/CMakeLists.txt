# spir::log: the session log (docs/log-format.md), frames.csv, the link model
# and link scenarios (docs/link-faults.md), and a player that feeds a log to an
# engine through a modelled link, as the station received it.
spir_add_library(log
  src/frames_csv.cpp
  src/link_model.cpp
  src/link_scenario.cpp
  src/log.cpp
  src/log_player.cpp
  src/mcap_format.cpp
  src/mcap_log_reader.cpp
  src/mcap_log_writer.cpp
  src/mcap_reader.cpp
  src/mcap_writer.cpp
  src/ros2.cpp
  src/ros2_robot.cpp
)
# MCAP's chunk compression and CRC: Debian's libzstd, liblz4 and zlib.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SPIR_MCAP_CODECS REQUIRED IMPORTED_TARGET libzstd liblz4)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(spir_log PUBLIC spir::engine opencv_core
                               PRIVATE $<BUILD_INTERFACE:spir_engine_yaml> yaml-cpp
                                       PkgConfig::SPIR_MCAP_CODECS ZLIB::ZLIB
                                       nlohmann_json::nlohmann_json)
target_compile_definitions(spir_log PRIVATE SPIR_VERSION_STRING="${PROJECT_VERSION}")
