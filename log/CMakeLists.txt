# spir::log: the session log (docs/log-format.md), frames.csv, the link model
# and link scenarios (docs/link-faults.md), and a player that feeds a log to an
# engine through a modelled link, as the station received it.
add_library(spir_log
  src/frames_csv.cpp
  src/link_model.cpp
  src/link_scenario.cpp
  src/log.cpp
  src/log_player.cpp
)
add_library(spir::log ALIAS spir_log)
set_target_properties(spir_log PROPERTIES EXPORT_NAME log OUTPUT_NAME spir_log)
target_include_directories(spir_log PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(spir_log PUBLIC spir::engine opencv_core
                               PRIVATE $<BUILD_INTERFACE:spir_engine_yaml> yaml-cpp)
target_compile_features(spir_log PUBLIC cxx_std_20)
spir_set_warnings(spir_log)
