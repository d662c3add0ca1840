# depth/: everything between a depth network and the estimator (paper sections 3.3-3.6).
#  mdevio::depth — the provider interface, the asynchronous worker, affine alignment, the
#    variance gate, MDE depth initialization (MDI) and ordinal-pair selection. OpenCV core and
#    Eigen only: the estimator (backend/) links it and never sees a file format.
#  mdevio::depth_providers — the back-ends: ONNX network (OpenCV dnn), precomputed files
#    (datasets' readers), the simulator's networks.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc dnn)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_library(mdevio_depth
  src/depth_worker.cpp
  src/affine_alignment.cpp
  src/depth_prior_options.cpp
  src/mde_depth_initialization.cpp
  src/ordinal_pair_selection.cpp
)
add_library(mdevio::depth ALIAS mdevio_depth)
target_include_directories(mdevio_depth
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_depth
  PUBLIC mdevio::frontend mdevio::factors Eigen3::Eigen opencv_core Threads::Threads)
target_compile_features(mdevio_depth PUBLIC cxx_std_17)
set_target_properties(mdevio_depth PROPERTIES POSITION_INDEPENDENT_CODE ON)
mdevio_set_warnings(mdevio_depth)
# mdevio_depth_providers is not installed (it needs the simulator and the dataset readers), so
# neither are its headers.
set_target_properties(mdevio_depth PROPERTIES EXPORT_NAME depth)
install(TARGETS mdevio_depth EXPORT mdevioTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "onnx_depth_provider.h" EXCLUDE
        PATTERN "file_depth_provider.h" EXCLUDE
        PATTERN "simulated_depth_provider.h" EXCLUDE)

add_library(mdevio_depth_providers
  src/onnx_depth_provider.cpp
  src/file_depth_provider.cpp
  src/simulated_depth_provider.cpp
)
add_library(mdevio::depth_providers ALIAS mdevio_depth_providers)
target_include_directories(mdevio_depth_providers
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_depth_providers
  PUBLIC mdevio::depth mdevio::simulator mdevio::datasets
  PRIVATE opencv_imgproc opencv_dnn)
target_compile_features(mdevio_depth_providers PUBLIC cxx_std_17)
set_target_properties(mdevio_depth_providers PROPERTIES POSITION_INDEPENDENT_CODE ON)
mdevio_set_warnings(mdevio_depth_providers)
