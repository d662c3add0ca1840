// EuRoC / Kalibr sensor.yaml files of cam0 and imu0: read into and written from the calibration
// structs. Key names are those of the real EuRoC files, so other EuRoC readers (Kimera's
// cv::FileStorage, OpenVINS' and VINS-Mono's converters) read what we write.
#pragma once

#include <string>

#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

// Keys: T_BS {cols, rows, data}, rate_hz, resolution [w, h], camera_model (pinhole),
// intrinsics [fu, fv, cu, cv], distortion_model (radial-tangential | equidistant),
// distortion_coefficients (4 values). Throws DatasetError naming file, line and key.
CameraCalibration ReadEurocCameraYaml(const std::string& path);

// Keys: T_BS, rate_hz, gyroscope_noise_density, gyroscope_random_walk,
// accelerometer_noise_density, accelerometer_random_walk.
ImuCalibration ReadEurocImuYaml(const std::string& path);

// Writes the same keys in the same layout as the real files (a leading "%YAML:1.0" line, which
// OpenCV's FileStorage wants and yaml-cpp ignores). Numbers are written in the shortest form that
// reads back to the identical double. distortion_model "none" is written as radial-tangential
// with zero coefficients, the form every EuRoC reader understands.
void WriteEurocCameraYaml(const std::string& path, const CameraCalibration& camera,
                          const std::string& comment = "MDE-VIO camera");
void WriteEurocImuYaml(const std::string& path, const ImuCalibration& imu,
                       const std::string& comment = "MDE-VIO IMU");

}  // namespace mdevio::datasets
