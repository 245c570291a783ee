# The programs' mains (their libraries are under samples/ too, added from the
# top level). A sanitizer build may compile them lighter (SPIR_DRIVER_FLAGS).
add_compile_options(${SPIR_DRIVER_FLAGS})
# One folder per program; each uses only the public headers.
add_subdirectory(spir_ingest)
add_subdirectory(spir_sim)
add_subdirectory(spir_soak)
add_subdirectory(spir_study)
add_subdirectory(spir_stats)
add_subdirectory(spir_log)
add_subdirectory(spir_report)
add_subdirectory(spir_import_kitti)
add_subdirectory(spir_replay)
add_subdirectory(spir_view)
add_subdirectory(spir_robot)
add_subdirectory(spir_station)
