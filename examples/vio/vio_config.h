// Configuration of the VIO programs: a YAML file with VINS-Mono's keys where VINS-Mono has one
// (docs/backend.md lists them all), mapped onto the option structs of the frontend, the
// initializer and the estimator. Values the file does not give stay unset (std::nullopt) or at
// the structs' defaults; the program fills calibration from the sequence.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "mdevio/backend/estimator_options.h"
#include "mdevio/backend/initializer_options.h"
#include "mdevio/frontend/camera_config.h"
#include "mdevio/frontend/klt_tracker_options.h"

namespace mdevio::vio {

struct VioConfig {
  std::optional<CameraConfig> camera;        // image_width/height, projection/distortion
  std::optional<Eigen::Matrix3d> R_i_c;      // extrinsicRotation: camera in the IMU frame
  std::optional<Eigen::Vector3d> p_i_c;      // extrinsicTranslation
  std::optional<double> acc_n, gyr_n, acc_w, gyr_w;
  backend::EstimatorOptions estimator;
  backend::InitializerOptions init;
  KltTrackerOptions tracker;
};

// Throws std::runtime_error "<file>: key '<key>': <what>" for an unknown key or an invalid
// value, "<file>: ..." for an unreadable file or a YAML syntax error. An OpenCV "%YAML:1.0"
// header line is skipped. An empty file gives the defaults.
VioConfig LoadVioConfig(const std::string& file);

}  // namespace mdevio::vio
