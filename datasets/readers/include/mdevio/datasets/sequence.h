// In-memory description of a visual-inertial sequence, independent of any file format.
// Readers fill it; writers (and the simulator) emit it. The estimator never includes this.
// Cheap to hold: images and depth maps are paths, loaded on demand (image_io.h, depth_map_io.h).
// Frames and units: see docs/datasets.md. Times are int64 nanoseconds throughout.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mdevio::datasets {

struct CameraCalibration {
  std::string camera_model = "pinhole";      // "pinhole"
  std::string distortion_model = "radtan";   // "radtan", "equidistant" or "none"
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> distortion;            // radtan: k1 k2 p1 p2; equidistant: k1..k4
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();  // camera in body (EuRoC T_BS)
  double rate_hz = 0;
};

// Continuous-time noise densities, as in EuRoC/Kalibr sensor.yaml.
struct ImuCalibration {
  double acc_n = 0;  // accelerometer_noise_density  [m/s^2/sqrt(Hz)]
  double gyr_n = 0;  // gyroscope_noise_density      [rad/s/sqrt(Hz)]
  double acc_w = 0;  // accelerometer_random_walk    [m/s^3/sqrt(Hz)]
  double gyr_w = 0;  // gyroscope_random_walk        [rad/s^2/sqrt(Hz)]
  double rate_hz = 0;
  Eigen::Isometry3d T_b_i = Eigen::Isometry3d::Identity();  // IMU in body
};

// One IMU sample in the IMU frame i (ImuCalibration::T_b_i places it in the body).
struct ImuRecord {
  int64_t t_ns = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();  // [m/s^2], IMU frame
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();  // [rad/s], IMU frame
};

struct FrameRecord {
  int64_t t_ns = 0;
  // Absolute as the readers produce it, or relative to Sequence::root; M3ED frames hold an
  // "hdf5:<file>|<dataset>|<index>" reference. Load with LoadFrameImage().
  std::string image_path;
  std::string depth_path;  // optional: ground-truth or network depth; LoadFrameDepth()
};

// Pose of the body frame b in the world w (z up unless a reader is told otherwise), with the
// extra states of EuRoC ground truth.
struct GroundTruthRecord {
  int64_t t_ns = 0;
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();  // gyroscope bias [rad/s]
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();  // accelerometer bias [m/s^2]
};

struct Sequence {
  std::string name;  // the dataset folder's (or file's) name
  std::string root;  // folder the relative paths refer to
  CameraCalibration camera;
  ImuCalibration imu;
  std::vector<FrameRecord> frames;
  std::vector<ImuRecord> imu_records;
  std::vector<GroundTruthRecord> ground_truth;  // empty when the dataset has none
};

}  // namespace mdevio::datasets
