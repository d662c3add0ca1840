// InputFromRosbag (vio_input.h): compiled when MDEVIO_WITH_ROS found librosbag_storage.
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "mdevio/datasets/rosbag_reader.h"
#include "vio_config.h"
#include "vio_input.h"

namespace mdevio::vio {

VioInput InputFromRosbag(const std::string& bag_path, const VioConfig& config,
                         const std::string& config_path) {
  if (!config.camera)
    throw std::runtime_error(config_path + ": --bag " + bag_path + ": a bag has no calibration; "
                             "give image_width, image_height and projection_parameters (and "
                             "distortion_parameters) in the configuration");
  if (!config.R_i_c)
    throw std::runtime_error(config_path + ": --bag " + bag_path + ": a bag has no calibration; "
                             "give extrinsicRotation and extrinsicTranslation (or body_T_cam0) "
                             "in the configuration");
  datasets::RosbagTopics topics;
  if (config.image_topic) topics.image = *config.image_topic;
  if (config.imu_topic) topics.imu = *config.imu_topic;
  auto bag = std::make_shared<const datasets::RosbagReader>(bag_path, topics);
  if (bag->width() != config.camera->width || bag->height() != config.camera->height)
    throw std::runtime_error(config_path + ": key 'image_width': the images on '" +
                             topics.image + "' in " + bag_path + " are " +
                             std::to_string(bag->width()) + "x" + std::to_string(bag->height()) +
                             ", the configuration says " + std::to_string(config.camera->width) +
                             "x" + std::to_string(config.camera->height));
  std::printf("bag %s: %zu images (%s) on %s%s, %zu IMU messages on %s%s\n", bag_path.c_str(),
              bag->frame_t_ns().size(), bag->image_description().c_str(), topics.image.c_str(),
              config.image_topic ? "" : " (default)", bag->imu_records().size(),
              topics.imu.c_str(), config.imu_topic ? "" : " (default)");
  if (bag->out_of_order_images() + bag->out_of_order_imu() > 0)
    std::printf("bag %s: sorted by header.stamp: %zu images and %zu IMU messages were recorded "
                "after a later-stamped one\n", bag_path.c_str(), bag->out_of_order_images(),
                bag->out_of_order_imu());
  // Through InputFromSequence for its checks; the images then come from the bag.
  datasets::Sequence s;
  s.name = bag->name();
  s.root = bag_path;
  s.camera.width = bag->width();
  s.camera.height = bag->height();
  s.camera.T_b_c.linear() = *config.R_i_c;
  s.camera.T_b_c.translation() = *config.p_i_c;
  for (size_t k = 0; k < bag->frame_t_ns().size(); ++k)
    s.frames.push_back({bag->frame_t_ns()[k], "", ""});
  s.imu_records = bag->imu_records();
  VioInput in = InputFromSequence(std::move(s));
  in.image = [bag](size_t k) { return bag->Image(k); };
  in.owner = bag;
  return in;
}

}  // namespace mdevio::vio
