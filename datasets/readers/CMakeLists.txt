# mdevio::datasets — readers and writers of sequence formats (EuRoC ASL, TartanAir v1,
# TartanGround, M3ED HDF5) and depth maps on disk. Outside the estimator, which never sees a
# file format.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(yaml-cpp REQUIRED)
# FindHDF5 probes the C compiler wrapper even for the C API; the project itself is C++ only.
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)

add_library(mdevio_datasets
  src/dataset_error.cpp
  src/text_table.cpp
  src/npy.cpp
  src/image_io.cpp
  src/depth_map_io.cpp
  src/euroc_sensor_yaml.cpp
  src/euroc_reader.cpp
  src/euroc_writer.cpp
  src/tartanair_reader.cpp
  src/hdf5_file.cpp
  src/m3ed_reader.cpp
)
add_library(mdevio::datasets ALIAS mdevio_datasets)
target_include_directories(mdevio_datasets
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(mdevio_datasets SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(mdevio_datasets
  PUBLIC Eigen3::Eigen opencv_core opencv_imgcodecs
  PRIVATE opencv_imgproc yaml-cpp ${HDF5_C_LIBRARIES})
target_compile_definitions(mdevio_datasets PRIVATE ${HDF5_C_DEFINITIONS})
target_compile_features(mdevio_datasets PUBLIC cxx_std_17)
set_target_properties(mdevio_datasets PROPERTIES POSITION_INDEPENDENT_CODE ON)
mdevio_set_warnings(mdevio_datasets)

# mdevio::rosbag — ROS 1 bags without a running ROS (rosbag_reader.h, rosbag_writer.h,
# ros_image.h) and mdevio_euroc_to_bag; only when cmake/MdevioRos.cmake found the packages.
if(MDEVIO_HAVE_ROSBAG)
  add_library(mdevio_rosbag STATIC src/ros_image.cpp src/rosbag_reader.cpp src/rosbag_writer.cpp)
  add_library(mdevio::rosbag ALIAS mdevio_rosbag)
  target_link_libraries(mdevio_rosbag PUBLIC mdevio::datasets PRIVATE mdevio_ros_bag_deps
                        opencv_imgproc)
  set_target_properties(mdevio_rosbag PROPERTIES POSITION_INDEPENDENT_CODE ON)
  mdevio_set_warnings(mdevio_rosbag)
  find_package(CLI11 CONFIG REQUIRED)
  add_executable(mdevio_euroc_to_bag tools/mdevio_euroc_to_bag.cpp)
  target_link_libraries(mdevio_euroc_to_bag PRIVATE mdevio::rosbag CLI11::CLI11)
  mdevio_set_warnings(mdevio_euroc_to_bag)
endif()
