# ROS 1 (Debian 12's Noetic-level packages), optional: docs/datasets.md ("ROS bags") and
# docs/ros_node.md. MDEVIO_WITH_ROS:
#   AUTO (default)  the bag reader when librosbag-storage-dev and libsensor-msgs-dev are
#                   installed, the node when libroscpp-dev, libnav-msgs-dev and libtf2-msgs-dev
#                   are too; otherwise a status line and nothing else changes
#   ON              both are required (configuring fails naming what is missing)
#   OFF             neither is looked for
# Results: MDEVIO_HAVE_ROSBAG, MDEVIO_HAVE_ROS_NODE and the interface targets
# mdevio_ros_bag_deps (rosbag_storage + message headers) and mdevio_ros_node_deps (roscpp).
#
# Found with find_path/find_library, not pkg-config: Debian's rosbag_storage.pc requires a
# pluginlib.pc that is not shipped, and its pluginlib/class_loader headers sit one folder deeper
# (/usr/include/pluginlib/pluginlib/...) and include ROS 2 utility headers (rcpputils, rcutils,
# ament_index_cpp).
set(MDEVIO_WITH_ROS AUTO CACHE STRING "ROS 1 bag reader and node: AUTO, ON or OFF")
set_property(CACHE MDEVIO_WITH_ROS PROPERTY STRINGS AUTO ON OFF)
string(TOUPPER "${MDEVIO_WITH_ROS}" _mdevio_ros)
if(NOT _mdevio_ros MATCHES "^(AUTO|ON|OFF)$")
  message(FATAL_ERROR "MDEVIO_WITH_ROS must be AUTO, ON or OFF (got '${MDEVIO_WITH_ROS}')")
endif()
set(MDEVIO_HAVE_ROSBAG OFF)
set(MDEVIO_HAVE_ROS_NODE OFF)

# _mdevio_ros_find(<out list of missing> <prefix> HEADERS <var:header>... LIBS <lib>...)
macro(_mdevio_ros_find missing)
  cmake_parse_arguments(_f "" "" "HEADERS;LIBS" ${ARGN})
  foreach(_h ${_f_HEADERS})
    string(REPLACE ":" ";" _hv "${_h}")
    list(GET _hv 0 _var)
    list(GET _hv 1 _file)
    list(GET _hv 2 _suffix)
    if(_suffix STREQUAL ".")
      find_path(${_var} ${_file})
    else()
      find_path(${_var} ${_file} PATH_SUFFIXES ${_suffix})
    endif()
    mark_as_advanced(${_var})
    if(NOT ${_var})
      list(APPEND ${missing} ${_file})
    endif()
  endforeach()
  foreach(_l ${_f_LIBS})
    find_library(MDEVIO_ROS_LIB_${_l} ${_l})
    mark_as_advanced(MDEVIO_ROS_LIB_${_l})
    if(NOT MDEVIO_ROS_LIB_${_l})
      list(APPEND ${missing} lib${_l})
    endif()
  endforeach()
endmacro()

if(NOT _mdevio_ros STREQUAL "OFF")
  set(_bag_missing)
  _mdevio_ros_find(_bag_missing
    HEADERS MDEVIO_ROS_ROSBAG_INC:rosbag/bag.h:.
            MDEVIO_ROS_MSGS_INC:sensor_msgs/Image.h:.
            MDEVIO_ROS_PLUGINLIB_INC:pluginlib/class_loader.hpp:pluginlib
            MDEVIO_ROS_CLASSLOADER_INC:class_loader/class_loader.hpp:class_loader
            MDEVIO_ROS_RCPPUTILS_INC:rcpputils/shared_library.hpp:rcpputils
            MDEVIO_ROS_RCUTILS_INC:rcutils/types.h:rcutils
            MDEVIO_ROS_AMENT_INC:ament_index_cpp/get_resource.hpp:ament_index_cpp
    LIBS rosbag_storage roscpp_serialization rostime cpp_common console_bridge class_loader)
  if(NOT _bag_missing)
    set(MDEVIO_HAVE_ROSBAG ON)
    add_library(mdevio_ros_bag_deps INTERFACE)
    target_include_directories(mdevio_ros_bag_deps SYSTEM INTERFACE
      ${MDEVIO_ROS_ROSBAG_INC} ${MDEVIO_ROS_MSGS_INC} ${MDEVIO_ROS_PLUGINLIB_INC}
      ${MDEVIO_ROS_CLASSLOADER_INC} ${MDEVIO_ROS_RCPPUTILS_INC} ${MDEVIO_ROS_RCUTILS_INC}
      ${MDEVIO_ROS_AMENT_INC})
    target_link_libraries(mdevio_ros_bag_deps INTERFACE
      ${MDEVIO_ROS_LIB_rosbag_storage} ${MDEVIO_ROS_LIB_roscpp_serialization}
      ${MDEVIO_ROS_LIB_rostime} ${MDEVIO_ROS_LIB_cpp_common} ${MDEVIO_ROS_LIB_console_bridge}
      ${MDEVIO_ROS_LIB_class_loader})
    set(_node_missing)
    _mdevio_ros_find(_node_missing
      HEADERS MDEVIO_ROS_ROSCPP_INC:ros/ros.h:.
              MDEVIO_ROS_NAV_INC:nav_msgs/Odometry.h:.
              MDEVIO_ROS_TF2MSGS_INC:tf2_msgs/TFMessage.h:.
      LIBS roscpp rosconsole xmlrpcpp)
    find_package(Boost QUIET COMPONENTS system thread)
    if(NOT Boost_FOUND)
      list(APPEND _node_missing "boost system/thread")
    endif()
    if(NOT _node_missing)
      set(MDEVIO_HAVE_ROS_NODE ON)
      add_library(mdevio_ros_node_deps INTERFACE)
      target_include_directories(mdevio_ros_node_deps SYSTEM INTERFACE ${MDEVIO_ROS_ROSCPP_INC}
        ${MDEVIO_ROS_NAV_INC} ${MDEVIO_ROS_TF2MSGS_INC})
      target_link_libraries(mdevio_ros_node_deps INTERFACE mdevio_ros_bag_deps
        ${MDEVIO_ROS_LIB_roscpp} ${MDEVIO_ROS_LIB_rosconsole} ${MDEVIO_ROS_LIB_xmlrpcpp}
        Boost::system Boost::thread)
    endif()
  endif()
  if(MDEVIO_HAVE_ROSBAG)
    if(MDEVIO_HAVE_ROS_NODE)
      message(STATUS "MDEVIO_WITH_ROS=${MDEVIO_WITH_ROS}: ROS 1 bag reader and node")
    else()
      message(STATUS "MDEVIO_WITH_ROS=${MDEVIO_WITH_ROS}: ROS 1 bag reader; no node (missing: "
                     "${_node_missing}; apt-get install libroscpp-dev libnav-msgs-dev "
                     "libtf2-msgs-dev)")
    endif()
  else()
    message(STATUS "MDEVIO_WITH_ROS=${MDEVIO_WITH_ROS}: no ROS 1 bag reader or node (missing: "
                   "${_bag_missing}; docs/datasets.md \"ROS bags\")")
  endif()
  if(_mdevio_ros STREQUAL "ON" AND NOT MDEVIO_HAVE_ROS_NODE)
    message(FATAL_ERROR "MDEVIO_WITH_ROS=ON but ROS 1 packages are missing: ${_bag_missing} "
                        "${_node_missing} (scripts/install_deps.sh installs them)")
  endif()
else()
  message(STATUS "MDEVIO_WITH_ROS=OFF: no ROS 1 bag reader or node")
endif()
