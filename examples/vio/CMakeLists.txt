# mdevio_vio: the VIO program (KLT/DIFT frontend, depth worker, sliding-window smoother), any
# variant. mdevio_vio_app holds what every VIO program shares: the YAML configuration, the input
# and the runner (examples/variants/ builds one program per variant on it).
find_package(CLI11 CONFIG REQUIRED)
find_package(yaml-cpp REQUIRED)
# The YAML configuration on its own: it needs the estimator's option headers (plain structs) and
# the frontend's and depth's Validate(), not the estimator, so that its tests and fuzz target
# (tests/fuzz/) build without the whole program.
add_library(mdevio_vio_config STATIC vio_config.cpp)
add_library(mdevio::vio_config ALIAS mdevio_vio_config)
target_include_directories(mdevio_vio_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/backend/include)
target_link_libraries(mdevio_vio_config PUBLIC mdevio::depth mdevio::frontend mdevio::datasets
                      PRIVATE yaml-cpp)
mdevio_set_warnings(mdevio_vio_config)
add_library(mdevio_vio_app STATIC vio_input.cpp vio_runner.cpp vio_stream.cpp fault_injection.cpp)
add_library(mdevio::vio_app ALIAS mdevio_vio_app)
# examples/ for camera_from_calibration.h, shared with frontend_suite.
target_include_directories(mdevio_vio_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(mdevio_vio_app PUBLIC
  mdevio::vio_config mdevio::backend mdevio::frontend mdevio::datasets mdevio::simulator
  mdevio::depth_providers
  PRIVATE yaml-cpp CLI11::CLI11)
mdevio_set_warnings(mdevio_vio_app)
# --bag: the ROS 1 bag reader when cmake/MdevioRos.cmake found it, else a clear error.
if(MDEVIO_HAVE_ROSBAG)
  target_sources(mdevio_vio_app PRIVATE vio_input_rosbag.cpp)
  target_link_libraries(mdevio_vio_app PRIVATE mdevio::rosbag)
else()
  target_sources(mdevio_vio_app PRIVATE vio_input_no_rosbag.cpp)
endif()
add_executable(mdevio_vio mdevio_vio.cpp)
target_link_libraries(mdevio_vio PRIVATE mdevio::vio_app)
mdevio_set_warnings(mdevio_vio)
