# ROS 1 tests (only with MDEVIO_WITH_ROS; cmake/MdevioRos.cmake). The bag reader's unit test is
# tests/datasets/test_rosbag_reader.cpp. Shared data (fixture ros_bag_data, make_bag_fixture.sh):
# 15 s of the simulator's textured room as a EuRoC folder and as mono8 and jpeg bags, and
# mdevio_vio's run on the folder.
find_package(CLI11 CONFIG REQUIRED)
set(_vio $<TARGET_FILE:mdevio_vio>)
set(_fixture ${CMAKE_CURRENT_BINARY_DIR}/bag_data)
add_test(NAME ros_bag_data
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_bag_fixture.sh ${_vio}
                 $<TARGET_FILE:mdevio_simulate> $<TARGET_FILE:mdevio_euroc_to_bag>
                 ${PROJECT_SOURCE_DIR}/config/sim_default.yaml ${_fixture} rich_handheld 1 15)
set_tests_properties(ros_bag_data PROPERTIES FIXTURES_SETUP ros_bag_data LABELS e2e TIMEOUT 600
                     COST 46)  # ctest -j starts the costliest first (a fresh clone: no timings)
# mdevio_vio --bag on the mono8 bag: the same pipeline on the same pixels and numbers as the
# folder, so the same trajectory file (measured: identical, ATE 5.1 mm).
add_test(NAME vio_bag_vs_folder_mono8
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_bag_e2e.sh ${_vio}
                 $<TARGET_FILE:mdevio_eval> ${_fixture} mono8
                 ${CMAKE_CURRENT_BINARY_DIR}/bag_mono8 0.02 0)
# ... on the jpeg bag (CompressedImage on /cam0/image_raw/compressed, quality 95): other
# pixels, so only the ATE bound and a close ATE (measured 9.5 mm against the folder's 5.1 mm).
add_test(NAME vio_bag_vs_folder_jpeg
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_bag_e2e.sh ${_vio}
                 $<TARGET_FILE:mdevio_eval> ${_fixture} jpeg
                 ${CMAKE_CURRENT_BINARY_DIR}/bag_jpeg 0.02 0.01)
set_tests_properties(vio_bag_vs_folder_mono8 vio_bag_vs_folder_jpeg PROPERTIES
                     FIXTURES_REQUIRED ros_bag_data LABELS e2e TIMEOUT 600)

# Real EuRoC images and IMU (../shared/data/euroc_micro) through a bag, with VINS-Mono's EuRoC
# values (config/euroc_mono.yaml): the same frames and features as from the folder.
add_test(NAME vio_bag_vs_folder_euroc_micro
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_bag_euroc_micro.sh ${_vio}
                 $<TARGET_FILE:mdevio_euroc_to_bag> ${PROJECT_SOURCE_DIR}/config/euroc_mono.yaml
                 ${PROJECT_SOURCE_DIR}/../shared/data/euroc_micro
                 ${CMAKE_CURRENT_BINARY_DIR}/euroc_micro)
set_tests_properties(vio_bag_vs_folder_euroc_micro PROPERTIES LABELS data TIMEOUT 300
                     SKIP_RETURN_CODE 77)

if(MDEVIO_HAVE_ROS_NODE)
  add_executable(mdevio_bag_replay mdevio_bag_replay.cpp)
  target_link_libraries(mdevio_bag_replay PRIVATE mdevio_ros_node_deps Eigen3::Eigen CLI11::CLI11)
  mdevio_set_warnings(mdevio_bag_replay)
  # The node on a private master against mdevio_vio --bag on the mono8 bag, played in real
  # time: the node queues every message, so the poses equal the offline ones.
  add_test(NAME ros_node_loopback_vs_offline
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/node_loopback.sh ${_vio}
                   $<TARGET_FILE:mdevio_node> $<TARGET_FILE:mdevio_bag_replay> ${_fixture}
                   ${CMAKE_CURRENT_BINARY_DIR}/node_loopback 1.0 1e-6)
  set_tests_properties(ros_node_loopback_vs_offline PROPERTIES FIXTURES_REQUIRED ros_bag_data
                       LABELS e2e TIMEOUT 600 COST 36)
endif()
