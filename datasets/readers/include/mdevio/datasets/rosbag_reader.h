// A ROS 1 bag (format 2.0, as rosbag record and EuRoC's published bags write it) as a camera
// stream and an IMU stream, read with librosbag_storage and without a running ROS
// (docs/datasets.md, "ROS bags"). Built only with MDEVIO_WITH_ROS (cmake/MdevioRos.cmake).
//
// The image topic holds sensor_msgs/Image (mono8, bgr8, rgb8, bgra8, rgba8) or
// sensor_msgs/CompressedImage (jpeg, png); the IMU topic sensor_msgs/Imu. Times are the
// messages' header.stamp (not the bag's record time). Messages out of stamp order are sorted
// (counted in out_of_order_*); two messages of one topic with the same stamp are an error.
// Images stay in the bag and are decoded on demand; the index and the IMU are read at open.
// A bag carries no calibration: the camera, the extrinsic and the IMU noise come from the
// configuration.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

struct RosbagTopics {
  std::string image = "/cam0/image_raw";  // VINS-Mono's image_topic (EuRoC's bags)
  std::string imu = "/imu0";              // VINS-Mono's imu_topic
};

class RosbagReader {
 public:
  // Opens the bag and indexes both topics. Throws DatasetError naming the file (and the topic):
  // a missing or unreadable file, a topic the bag does not have (the error lists the bag's
  // topics and types), a topic of another message type, a topic without messages, duplicate
  // stamps, non-finite IMU values, images that change size.
  RosbagReader(const std::string& path, const RosbagTopics& topics);
  ~RosbagReader();
  RosbagReader(const RosbagReader&) = delete;
  RosbagReader& operator=(const RosbagReader&) = delete;

  const std::string& path() const;
  const RosbagTopics& topics() const;
  // The bag's file name without .bag (a sequence name).
  std::string name() const;
  // header.stamp of each image, strictly increasing.
  const std::vector<int64_t>& frame_t_ns() const;
  // The IMU messages, strictly increasing header.stamp; acc = linear_acceleration,
  // gyr = angular_velocity, as in the message's frame.
  const std::vector<ImuRecord>& imu_records() const;
  // Size of the images (every image has it; compressed images: the first one's, checked when
  // each is decoded).
  int width() const;
  int height() const;
  // The image topic's message type and encoding ("sensor_msgs/Image mono8",
  // "sensor_msgs/CompressedImage jpeg").
  std::string image_description() const;
  // Messages that came after a later-stamped one on their topic (sorted by stamp).
  size_t out_of_order_images() const;
  size_t out_of_order_imu() const;

  // Frame k (in stamp order), decoded; throws DatasetError naming the bag, topic and message.
  // Safe to call from several threads (reads are serialized).
  cv::Mat Image(size_t k, ImageColor color = ImageColor::kGray) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mdevio::datasets
