# Tests of the dataset readers and writers (mdevio::datasets). Tests that need ../shared/data
# skip with a message when it is absent.
foreach(t test_text_table test_euroc_reader test_euroc_writer test_depth_map_io
          test_tartanair_reader test_m3ed_reader)
  mdevio_add_test(${t} mdevio::datasets)
endforeach()
# The ROS 1 bag reader, on bags the test writes (only with MDEVIO_WITH_ROS).
if(MDEVIO_HAVE_ROSBAG)
  mdevio_add_test(test_rosbag_reader mdevio::rosbag mdevio::simulator mdevio_ros_bag_deps)
endif()
