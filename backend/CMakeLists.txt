# backend/: the sliding-window estimator and its visual-inertial initialization.
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)

# --- initialization ---
# mdevio::backend_init — vision-only SfM over the window, visual-inertial
# alignment (gyro bias, velocities, gravity, scale) and the initializer tying them.
add_library(mdevio_backend_init
  src/initial_sfm.cpp
  src/visual_inertial_alignment.cpp
  src/initializer.cpp
)
add_library(mdevio::backend_init ALIAS mdevio_backend_init)
target_include_directories(mdevio_backend_init
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_backend_init
  PUBLIC mdevio::factors Eigen3::Eigen Ceres::ceres
  PRIVATE opencv_core opencv_calib3d)
target_compile_features(mdevio_backend_init PUBLIC cxx_std_17)
set_target_properties(mdevio_backend_init PROPERTIES POSITION_INDEPENDENT_CODE ON)
mdevio_set_warnings(mdevio_backend_init)
# --- end initialization ---

# --- estimator ---
# mdevio::backend — the sliding-window smoother: feature manager, estimator options, estimator.
add_library(mdevio_backend
  src/estimator_options.cpp
  src/feature_manager.cpp
  src/sliding_window_estimator.cpp
  src/sliding_window_depth.cpp
)
add_library(mdevio::backend ALIAS mdevio_backend)
target_include_directories(mdevio_backend
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_backend
  PUBLIC mdevio::backend_init mdevio::factors mdevio::frontend mdevio::depth Eigen3::Eigen
         Ceres::ceres)
target_compile_features(mdevio_backend PUBLIC cxx_std_17)
set_target_properties(mdevio_backend PROPERTIES POSITION_INDEPENDENT_CODE ON)
mdevio_set_warnings(mdevio_backend)
# --- end estimator ---

# backend_init is installed too: mdevio::backend links it publicly. One header directory holds
# both libraries' headers.
set_target_properties(mdevio_backend_init PROPERTIES EXPORT_NAME backend_init)
set_target_properties(mdevio_backend PROPERTIES EXPORT_NAME backend)
install(TARGETS mdevio_backend_init mdevio_backend EXPORT mdevioTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
