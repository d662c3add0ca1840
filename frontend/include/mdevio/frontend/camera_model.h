#pragma once
// A camera model: pixel <-> ray. Undistortion is done per feature point (Lift), never on whole
// images. Implementations are immutable after construction, hence safe to share between threads.

#include <memory>

#include <Eigen/Core>

#include "mdevio/frontend/camera_config.h"

namespace mdevio {

class CameraModel {
 public:
  // Lift stops when the residual of the inverted distortion, on the normalized (distorted) plane,
  // is below this; at f = 460 px that is < 1e-7 px.
  static constexpr double kLiftTolerance = 1e-10;

  virtual ~CameraModel() = default;

  const CameraConfig& config() const { return config_; }
  int width() const { return config_.width; }
  int height() const { return config_.height; }

  // Pixel (u right, v down; pixel centers at integers as in OpenCV) -> unit ray in the camera
  // frame. Returns false (and leaves *ray_c untouched) when the undistortion does not converge or
  // the pixel lies outside the region where the distortion is invertible.
  virtual bool LiftToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_c) const = 0;

  // Pixel -> point (x, y) on the normalized plane z = 1, i.e. (X/Z, Y/Z). Also false for rays at or
  // beyond 90 degrees from the optical axis (possible with fisheye lenses).
  virtual bool LiftToPlane(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const;

  // Point in the camera frame (any positive scale) -> pixel. Returns false when the point is
  // outside the model's valid field of view (behind a pinhole camera, or beyond the angle where
  // the distortion stops being monotonic and hence invertible). The pixel may be outside the image.
  virtual bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* pixel) const = 0;

  // True if the pixel lies at least border_px inside the image: border <= u <= width-1-border.
  bool IsInImage(const Eigen::Vector2d& pixel, double border_px = 0.0) const;

 protected:
  explicit CameraModel(const CameraConfig& config) : config_(config) {}

 private:
  CameraConfig config_;
};

// Validates the config (std::invalid_argument naming the field) and builds the model it names.
std::unique_ptr<CameraModel> CreateCameraModel(const CameraConfig& config);

}  // namespace mdevio
