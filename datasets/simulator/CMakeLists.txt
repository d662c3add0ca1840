# mdevio::simulator — textured worlds, ray-cast images, exact-derivative trajectories, IMU, the
# named suite, and EuRoC output. Outside the estimator.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(mdevio_simulator
  src/texture.cpp
  src/procedural_textures.cpp
  src/world.cpp
  src/worlds.cpp
  src/renderer.cpp
  src/image_sensor.cpp
  src/uniform_bspline.cpp
  src/parametric_trajectory.cpp
  src/euroc_trajectory.cpp
  src/imu_simulator.cpp
  src/scenario.cpp
  src/simulated_sequence.cpp
  src/simulated_depth_network.cpp
  src/suite.cpp
  src/sequence_output.cpp
)
add_library(mdevio::simulator ALIAS mdevio_simulator)
target_include_directories(mdevio_simulator
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_simulator
  PUBLIC mdevio::datasets Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs yaml-cpp Threads::Threads)
target_compile_features(mdevio_simulator PUBLIC cxx_std_17)
mdevio_set_warnings(mdevio_simulator)

find_package(CLI11 CONFIG REQUIRED)
add_executable(mdevio_simulate tools/mdevio_simulate.cpp)
target_link_libraries(mdevio_simulate PRIVATE mdevio::simulator CLI11::CLI11 opencv_imgcodecs)
mdevio_set_warnings(mdevio_simulate)
# Default for --shared-data: the reference data beside the checkout.
target_compile_definitions(mdevio_simulate PRIVATE
  MDEVIO_DEFAULT_SHARED_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../../../shared/data")
