// A sequence as the VIO programs consume it, from any reader (EuRoC, TartanAir/TartanGround,
// M3ED) or the simulator, expressed in the estimator's frames.
//
// The estimator's body frame is the IMU frame i (as in VINS-Mono), so the IMU samples are used
// as measured: no lever-arm or rotation correction of accelerations is needed. Datasets whose
// body frame b is not the IMU (TartanGround: b = camera) state T_b_i; the camera extrinsic
// becomes T_i_c = T_b_i^-1 T_b_c, and estimated poses go back to the body frame with
// T_w_b = T_w_i T_i_b before they are written, so they compare with the ground truth directly.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "mdevio/datasets/sequence.h"
#include "mdevio/factors/imu_preintegration.h"

namespace mdevio::vio {

struct VioInput {
  std::string name;
  datasets::CameraCalibration camera;  // camera.T_b_c holds T_i_c: the camera in the IMU frame
  datasets::ImuCalibration imu;        // noise densities as the sequence states them
  Eigen::Isometry3d T_i_b = Eigen::Isometry3d::Identity();  // the body in the IMU frame
  std::vector<ImuSample> imu_samples;  // IMU frame, strictly increasing times
  std::vector<int64_t> frame_t_ns;     // image stamps, strictly increasing
  std::vector<datasets::GroundTruthRecord> ground_truth;  // body frame; may be empty
  std::function<cv::Mat(size_t)> image;                   // grey or colour image of frame k
  // Ground-truth metric z-depth of frame k (CV_32F, 0 = no hit): the simulator only (empty
  // otherwise); it feeds the simulated depth networks. Safe to call from another thread.
  std::function<cv::Mat(size_t)> depth_gt;
  std::shared_ptr<const void> owner;                      // keeps the image source alive
};

// From a reader's Sequence (taken over). Throws std::runtime_error naming the sequence and the
// field when there are no frames, no IMU samples, non-finite samples, or a T_b_i that is not a
// rigid transform.
VioInput InputFromSequence(datasets::Sequence sequence);

// The median interval between consecutive IMU samples, s (0 with fewer than two samples): the
// period at which VINS-Mono's per-sample noise values are converted (vio_config.h).
double MedianImuPeriod(const std::vector<ImuSample>& samples);

// A simulator suite preset rendered on the fly (mdevio::sim::MakeSuiteScenario).
VioInput InputFromSimulator(const std::string& preset, uint64_t seed, double duration_s,
                            const std::string& shared_data_dir);

struct VioConfig;
// A ROS 1 bag (mdevio::datasets::RosbagReader) on the configuration's image_topic and
// imu_topic (EuRoC's /cam0/image_raw and /imu0 when the file gives none). A bag has no
// calibration: the configuration must give the camera (image_width, image_height,
// projection_parameters) and the extrinsic; the IMU frame is the body (T_i_b = I). Throws
// std::runtime_error naming config_path when they are missing or the images are not
// image_width x image_height, and DatasetError naming the bag and topic. In a build without
// MDEVIO_WITH_ROS it throws, saying so (vio_input_no_rosbag.cpp).
VioInput InputFromRosbag(const std::string& bag_path, const VioConfig& config,
                         const std::string& config_path);

}  // namespace mdevio::vio
