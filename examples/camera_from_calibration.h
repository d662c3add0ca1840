// A dataset's camera calibration as the frontend's CameraConfig: the one bridge between the
// readers' format-neutral CameraCalibration and the camera models (frontend/ knows no datasets).
#pragma once

#include <string>

#include "mdevio/datasets/sequence.h"
#include "mdevio/frontend/camera_config.h"

namespace mdevio {

// "none" (or no coefficients) becomes a plain pinhole; radtan and equidistant pass through.
// `source` names the calibration in CameraConfig::Validate()'s errors.
inline CameraConfig CameraConfigFromCalibration(const datasets::CameraCalibration& cal,
                                                const std::string& source) {
  CameraConfig cc;
  const bool pinhole = cal.distortion_model == "none" || cal.distortion.empty();
  cc.model = pinhole ? "pinhole" : cal.distortion_model;
  cc.width = cal.width;
  cc.height = cal.height;
  cc.fx = cal.fx;
  cc.fy = cal.fy;
  cc.cx = cal.cx;
  cc.cy = cal.cy;
  if (!pinhole) cc.distortion = cal.distortion;
  cc.source = source;
  return cc;
}

}  // namespace mdevio
