# spir::log: the session log (docs/log-format.md), frames.csv, the link model
# and link scenarios (docs/link-faults.md), and a player that feeds a log to an
# engine through a modelled link, as the station received it.
spir_add_library(log
  src/frames_csv.cpp
  src/link_model.cpp
  src/link_scenario.cpp
  src/log.cpp
  src/log_player.cpp
)
target_link_libraries(spir_log PUBLIC spir::engine opencv_core
                               PRIVATE $<BUILD_INTERFACE:spir_engine_yaml> yaml-cpp)
