# study/: the harness behind spir_study, spir_stats and spir_report --
# protocols, trials, modelled operators, the lap measures, the statistics and
# the report.
find_package(Boost 1.74 REQUIRED)  # Boost.Math's distributions (header-only)
add_library(spir_sample_study STATIC protocol.cpp lap.cpp trial.cpp operator_model.cpp study.cpp
                                     csv_table.cpp questionnaire.cpp questionnaire_screen.cpp stats.cpp studentized_range.cpp analysis.cpp report.cpp)
target_include_directories(spir_sample_study PUBLIC ${PROJECT_SOURCE_DIR}/samples)
target_link_libraries(spir_sample_study PUBLIC spir_sample_replay Boost::headers)
spir_set_warnings(spir_sample_study)
