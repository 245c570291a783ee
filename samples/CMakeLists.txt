# One folder per program; each uses only the public headers.
add_subdirectory(spir_ingest)
add_subdirectory(spir_narrowband)
add_subdirectory(spir_sim)
