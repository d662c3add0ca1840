# ROS 1 tests (only with MDEVIO_WITH_ROS; cmake/MdevioRos.cmake). The bag reader's unit test is
# tests/datasets/test_rosbag_reader.cpp.
find_package(CLI11 CONFIG REQUIRED)
set(_vio $<TARGET_FILE:mdevio_vio>)
set(_sim $<TARGET_FILE:mdevio_simulate>)
set(_to_bag $<TARGET_FILE:mdevio_euroc_to_bag>)
set(_config ${PROJECT_SOURCE_DIR}/config/sim_default.yaml)
# mdevio_vio --bag on 15 s of the textured room written as a mono8 bag, against the same
# sequence from the folder: the same pipeline on the same pixels and numbers.
add_test(NAME vio_bag_vs_folder_mono8
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_bag_e2e.sh ${_vio}
                 $<TARGET_FILE:mdevio_eval> ${_sim} ${_to_bag} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/bag_mono8 rich_handheld 1 15 mono8 0.02 0)
set_tests_properties(vio_bag_vs_folder_mono8 PROPERTIES LABELS e2e TIMEOUT 600)

if(MDEVIO_HAVE_ROS_NODE)
  add_executable(mdevio_bag_replay mdevio_bag_replay.cpp)
  target_link_libraries(mdevio_bag_replay PRIVATE mdevio_ros_node_deps Eigen3::Eigen CLI11::CLI11)
  mdevio_set_warnings(mdevio_bag_replay)
  # The node on a private master against mdevio_vio --bag on the same 12 s bag, played in real
  # time: the node queues every message, so the poses equal the offline ones.
  add_test(NAME ros_node_loopback_vs_offline
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/node_loopback.sh ${_vio} ${_sim} ${_to_bag}
                   $<TARGET_FILE:mdevio_node> $<TARGET_FILE:mdevio_bag_replay> ${_config}
                   ${CMAKE_CURRENT_BINARY_DIR}/node_loopback rich_handheld 1 12 1.0 1e-6)
  set_tests_properties(ros_node_loopback_vs_offline PROPERTIES LABELS e2e TIMEOUT 600
                       RUN_SERIAL TRUE)
endif()
