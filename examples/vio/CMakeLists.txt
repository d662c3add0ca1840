# mdevio_vio: the baseline VIO program (KLT frontend + sliding-window smoother).
# mdevio_vio_app holds what every VIO program shares: the YAML configuration and the input.
find_package(CLI11 CONFIG REQUIRED)
find_package(yaml-cpp REQUIRED)
add_library(mdevio_vio_app STATIC vio_config.cpp vio_input.cpp)
add_library(mdevio::vio_app ALIAS mdevio_vio_app)
# examples/ for camera_from_calibration.h, shared with frontend_suite.
target_include_directories(mdevio_vio_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(mdevio_vio_app PUBLIC
  mdevio::backend mdevio::frontend mdevio::datasets mdevio::simulator PRIVATE yaml-cpp)
mdevio_set_warnings(mdevio_vio_app)
add_executable(mdevio_vio mdevio_vio.cpp)
target_link_libraries(mdevio_vio PRIVATE mdevio::vio_app CLI11::CLI11)
mdevio_set_warnings(mdevio_vio)
