// Writes a camera stream and an IMU stream into a ROS 1 bag as sensor_msgs/Image (or
// sensor_msgs/CompressedImage) and sensor_msgs/Imu, the layout of EuRoC's published bags, with
// librosbag_storage and without a running ROS. Built only with MDEVIO_WITH_ROS. Used by
// mdevio_euroc_to_bag and the tests (a bag written from the simulator's frames).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/datasets/rosbag_reader.h"
#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

// How images are stored: raw sensor_msgs/Image with an encoding, or a CompressedImage.
enum class RosImageFormat { kMono8, kBgr8, kRgb8, kJpeg, kPng };
// "mono8", "bgr8", "rgb8", "jpeg", "png"; ParseRosImageFormat throws std::invalid_argument.
const char* RosImageFormatName(RosImageFormat f);
RosImageFormat ParseRosImageFormat(const std::string& name);

struct RosbagWriterOptions {
  RosImageFormat image_format = RosImageFormat::kMono8;
  int jpeg_quality = 95;
  bool lz4 = false;                  // lz4 chunk compression
  std::string image_frame_id = "cam0";
  std::string imu_frame_id = "imu0";
};

class RosbagWriter {
 public:
  // Creates (truncates) the bag. Throws DatasetError naming the file.
  RosbagWriter(const std::string& path, const RosbagTopics& topics,
               const RosbagWriterOptions& options = {});
  ~RosbagWriter();  // closes
  RosbagWriter(const RosbagWriter&) = delete;
  RosbagWriter& operator=(const RosbagWriter&) = delete;

  // header.stamp = t_ns; the bag's record time = record_t_ns (< 0: t_ns). An 8-bit image, 1 or
  // 3 channels (BGR), converted to the options' format. Throws DatasetError.
  void AddImage(int64_t t_ns, const cv::Mat& image, int64_t record_t_ns = -1);
  void AddImu(const ImuRecord& r, int64_t record_t_ns = -1);
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mdevio::datasets
