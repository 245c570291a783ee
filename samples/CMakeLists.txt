# One folder per program; each uses only the public headers.
add_subdirectory(spir_ingest)
add_subdirectory(spir_narrowband)
add_subdirectory(spir_sim)
add_subdirectory(spir_soak)
add_subdirectory(spir_import_kitti)
add_subdirectory(spir_replay)
add_subdirectory(spir_view)
