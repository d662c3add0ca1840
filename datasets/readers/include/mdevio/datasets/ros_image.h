// The pixels of ROS 1 image messages (sensor_msgs/Image, sensor_msgs/CompressedImage) as OpenCV
// images, from the messages' fields: no ROS types here, so the bag reader and the node share it
// without cv_bridge. Every error names where the message came from (a bag file or a node) and
// the topic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/datasets/image_io.h"

namespace mdevio::datasets {

// The fields of a sensor_msgs/Image, the data not copied.
struct RosRawImage {
  std::string encoding;
  uint32_t width = 0, height = 0, step = 0;  // step: bytes per row (rows may be padded)
  uint8_t is_bigendian = 0;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

// Where a message came from, for errors: "<source>: topic '<topic>': message <index> (stamp
// <s> s): <problem>".
struct RosMessageRef {
  std::string source;  // the bag file, or the node's name
  std::string topic;
  size_t index = 0;    // the message's place on its topic (0-based)
  int64_t stamp_ns = 0;
};

// The 8-bit encodings decoded: mono8, bgr8, rgb8, bgra8, rgba8 (8UC1 and 8UC3 as mono8 and
// bgr8). kGray gives CV_8UC1, kColor CV_8UC3 BGR, kUnchanged the message's channels (BGR
// order). Throws DatasetError naming the encoding when it is anything else (mono16, bayer_*,
// yuv422, 32FC1, ...) and when step/size do not hold width x height pixels.
cv::Mat DecodeRosImage(const RosRawImage& msg, ImageColor color, const RosMessageRef& ref);

// sensor_msgs/CompressedImage: `format` as the image_transport plugins write it ("jpeg",
// "png", "mono8; jpeg compressed bgr8", ...); the bytes are decoded with cv::imdecode.
// compressedDepth (16-bit depth PNG) and undecodable data throw DatasetError.
cv::Mat DecodeRosCompressedImage(const std::string& format, const uint8_t* data, size_t size,
                                 ImageColor color, const RosMessageRef& ref);

// The error text's prefix for a message: "topic '<topic>' message <index> (stamp <s> s)".
std::string DescribeRosMessage(const RosMessageRef& ref);

}  // namespace mdevio::datasets
