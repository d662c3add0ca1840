# Package export for cmake --install (README "Installing"). Two export sets, two targets files:
#   mdevioFactorsTargets.cmake  mdevio::factors (header-only; Eigen and Ceres)
#   mdevioTargets.cmake         mdevio::frontend, mdevio::depth, mdevio::backend_init,
#                               mdevio::backend (static libraries; also OpenCV and Threads)
# mdevioConfig.cmake loads the second one, and looks for OpenCV, only when a component other
# than factors is requested (or none is named), so a factors-only consumer needs no OpenCV.
include(CMakePackageConfigHelpers)

set(MDEVIO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/mdevio)

install(EXPORT mdevioFactorsTargets NAMESPACE mdevio:: DESTINATION ${MDEVIO_INSTALL_CMAKEDIR})
install(EXPORT mdevioTargets NAMESPACE mdevio:: DESTINATION ${MDEVIO_INSTALL_CMAKEDIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mdevioConfig.cmake.in
  ${PROJECT_BINARY_DIR}/mdevioConfig.cmake
  INSTALL_DESTINATION ${MDEVIO_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mdevioConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mdevioConfig.cmake
              ${PROJECT_BINARY_DIR}/mdevioConfigVersion.cmake
        DESTINATION ${MDEVIO_INSTALL_CMAKEDIR})
