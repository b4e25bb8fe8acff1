# install(): the libraries, their headers, the avs executable and an exported package, so
# another project can write find_package(avs) and link avs::model (avs::model_io, avs::optimize,
# avs::calib, avs::urdf when those layers were built). Tested by tests/consumer/ (CTest: Install.Consumer).
include(CMakePackageConfigHelpers)

set(avs_install_targets avs_model avs_optimize)
install(DIRECTORY model/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/model
        FILES_MATCHING PATTERN "*.h" PATTERN "io" EXCLUDE)
if(AVS_BUILD_IO)
  list(APPEND avs_install_targets avs_model_io)
  install(DIRECTORY model/io/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/model/io
          FILES_MATCHING PATTERN "*.h")
endif()
if(AVS_BUILD_CALIB)
  list(APPEND avs_install_targets avs_calib)
  install(DIRECTORY calib/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/calib
          FILES_MATCHING PATTERN "*.h")
endif()
if(AVS_BUILD_URDF)
  list(APPEND avs_install_targets avs_urdf)
  install(DIRECTORY urdf/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/urdf
          FILES_MATCHING PATTERN "*.h")
endif()
if(AVS_BUILD_APPS)
  list(APPEND avs_install_targets avs)
endif()

set(avs_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/avs)
install(TARGETS ${avs_install_targets} EXPORT avsTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT avsTargets NAMESPACE avs:: DESTINATION ${avs_cmake_dir})
configure_package_config_file(cmake/avsConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/avsConfig.cmake INSTALL_DESTINATION ${avs_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/avsConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/avsConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/avsConfigVersion.cmake
        DESTINATION ${avs_cmake_dir})
