# mdevio_node: the ROS 1 node in place of vins_estimator (docs/ros_node.md); only when
# cmake/MdevioRos.cmake found roscpp, nav_msgs and tf2_msgs.
add_executable(mdevio_node mdevio_node.cpp)
target_link_libraries(mdevio_node PRIVATE mdevio::vio_app mdevio::rosbag mdevio_ros_node_deps)
mdevio_set_warnings(mdevio_node)
