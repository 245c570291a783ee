# replay/: a log through the link model and the engine (the runner), the
# summary that spir_replay and spir_station both write, the paper's views
# (conditions B, C, D), condition A's front view, the soak, and SIGINT/SIGTERM as a stop request.
add_library(spir_sample_replay STATIC replay.cpp summary.cpp front_view.cpp conditions.cpp
                                      soak.cpp display.cpp signals.cpp)
target_include_directories(spir_sample_replay PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_sample_replay PUBLIC spir_sample_sim nlohmann_json::nlohmann_json
                                                opencv_videoio)
spir_set_warnings(spir_sample_replay)
