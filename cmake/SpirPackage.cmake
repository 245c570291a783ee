# Installs the libraries, their public headers and an exported CMake package so
# that an outside project can `find_package(spir CONFIG REQUIRED)` and link
# `spir::engine`, `spir::raster`, `spir::log` and the ground floor `spir::util`.
include(CMakePackageConfigHelpers)

set(SPIR_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/spir")

install(TARGETS spir_util spir_raster spir_engine spir_log
        EXPORT spirTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY util/include/ raster/include/ engine/include/ log/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

install(EXPORT spirTargets NAMESPACE spir:: DESTINATION ${SPIR_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/spirConfig.cmake.in
                              "${CMAKE_CURRENT_BINARY_DIR}/spirConfig.cmake"
                              INSTALL_DESTINATION ${SPIR_INSTALL_CMAKEDIR})
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/spirConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/spirConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/spirConfigVersion.cmake"
        DESTINATION ${SPIR_INSTALL_CMAKEDIR})
