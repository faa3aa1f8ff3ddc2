# Installs the library with an exported CMake package: find_package(lcgi) gives lcgi::lcgi.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS lcgi EXPORT lcgiTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/lcgi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h" PATTERN "app" EXCLUDE)
if(LCGI_BUILD_APP)
  install(TARGETS lcgi_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(EXPORT lcgiTargets NAMESPACE lcgi:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lcgi)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/lcgiConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/lcgiConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lcgi)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lcgiConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/lcgiConfig.cmake ${PROJECT_BINARY_DIR}/lcgiConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lcgi)
