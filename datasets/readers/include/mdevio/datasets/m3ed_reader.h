// M3ED sequences: one HDF5 file per sequence, as written by M3ED's rosbag2hdf5.py.
//   /ovc/left/data     uint8 (N, H, W) or (N, H, W, 1): the left OVC camera, grey
//   /ovc/ts            int64 (N,)   image times, MICROSECONDS (M3ED retimes the 25 Hz imagers
//                                   to multiples of 40000 us and the 400 Hz IMU to 2500 us)
//   /ovc/imu/accel     float64 (M, 3) m/s^2     /ovc/imu/omega  float64 (M, 3) rad/s
//   /ovc/imu/ts        int64 (M,)   microseconds
//   /ovc/left/calib/{camera_model, intrinsics, distortion_model, distortion_coeffs, resolution,
//                    T_to_prophesee_left}, /ovc/imu/calib/T_to_prophesee_left   (Kalibr values)
// Calibration comes from those calib groups, or from a Kalibr camchain-imucam YAML.
// Body frame = IMU frame (T_b_i = I); T_b_c = T_imu_cam. Times become int64 nanoseconds.
// Real M3ED files are LZF-compressed: reading them needs the LZF HDF5 plugin (Debian package
// hdf5-plugin-lzf); without it the reader says so.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

struct M3edReaderOptions {
  std::string camera_group = "/ovc/left";  // images at <camera_group>/data
  std::string image_times = "/ovc/ts";
  std::string imu_group = "/ovc/imu";      // accel, omega, ts
  int64_t time_unit_ns = 1000;             // M3ED stores microseconds
  // Kalibr camchain-imucam YAML (cam0: {camera_model, intrinsics, distortion_model,
  // distortion_coeffs, resolution, T_cam_imu, rostopic}). Empty: use the calib groups in the file.
  std::string camchain_yaml;
  std::string camchain_camera;  // key in the YAML; empty: the entry whose rostopic has camera_group
  // Kalibr IMU YAML (accelerometer_noise_density, accelerometer_random_walk,
  // gyroscope_noise_density, gyroscope_random_walk). Empty: the VN-100 values of M3ED's
  // build_system/calibration/vn100.yaml (1.372e-3, 5.0e-5, 6.10866e-5, 4.0e-6).
  std::string imu_yaml;
};

// Frames get image_path = Hdf5ImageRef(file, <camera_group>/data, index); LoadFrameImage reads
// them. IMU rows whose values are not finite (M3ED fills gaps with NaN) are skipped. Throws
// DatasetError naming file and dataset (or YAML line and key) on anything malformed.
Sequence ReadM3ed(const std::string& h5_path, const M3edReaderOptions& options = {});

// "hdf5:<file>|<dataset>|<index>": one image of an image stack inside an HDF5 file.
std::string Hdf5ImageRef(const std::string& file, const std::string& dataset, std::size_t index);
bool IsHdf5ImageRef(const std::string& path);
// CV_8UC1 (or CV_8UC3 for 3-channel stacks).
cv::Mat LoadHdf5Image(const std::string& ref);

}  // namespace mdevio::datasets
