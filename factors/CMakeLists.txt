# mdevio::factors — header-only Ceres factors in the VINS-Mono parameter layout.
# Depends on Eigen and Ceres only; nothing here may include OpenCV or other project code.
add_library(mdevio_factors INTERFACE)
add_library(mdevio::factors ALIAS mdevio_factors)
target_include_directories(mdevio_factors INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_factors INTERFACE Eigen3::Eigen Ceres::ceres)
target_compile_features(mdevio_factors INTERFACE cxx_std_17)
# Its own export set, so that find_package(mdevio COMPONENTS factors) loads no OpenCV.
set_target_properties(mdevio_factors PROPERTIES EXPORT_NAME factors)
install(TARGETS mdevio_factors EXPORT mdevioFactorsTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
