# mdevio::frontend — camera models, the KLT feature tracker and DIFT tracking-image composition.
# OpenCV and Eigen only: no file formats, no threads of its own.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc video calib3d features2d)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(mdevio_frontend
  src/camera_config.cpp
  src/camera_model.cpp
  src/pinhole_radtan_camera.cpp
  src/equidistant_camera.cpp
  src/depth_map.cpp
  src/depth_sampling.cpp
  src/dift.cpp
  src/occlusion_edges.cpp
  src/fundamental_rejection.cpp
  src/shi_tomasi_detector.cpp
  src/klt_tracker_options.cpp
  src/klt_tracker.cpp
)
add_library(mdevio::frontend ALIAS mdevio_frontend)
target_include_directories(mdevio_frontend
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_frontend
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_video opencv_calib3d opencv_features2d)
target_compile_features(mdevio_frontend PUBLIC cxx_std_17)
set_target_properties(mdevio_frontend PROPERTIES POSITION_INDEPENDENT_CODE ON)
mdevio_set_warnings(mdevio_frontend)
set_target_properties(mdevio_frontend PROPERTIES EXPORT_NAME frontend)
install(TARGETS mdevio_frontend EXPORT mdevioTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The detector's per-pixel eigenvalue loop only vectorizes when sqrt need not set errno (its
# argument is a sum of squares, never negative).
set_source_files_properties(src/shi_tomasi_detector.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-fno-math-errno>")
