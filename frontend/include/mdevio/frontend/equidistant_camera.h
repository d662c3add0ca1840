#pragma once
// Pinhole camera with equidistant (Kannala-Brandt) fisheye distortion, k1..k4, as Kalibr's
// "equidistant" and OpenCV's cv::fisheye. With theta the angle of the ray to the optical axis:
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   (x_d, y_d) = theta_d * (X, Y) / |(X, Y)|,   u = fx x_d + cx,  v = fy y_d + cy.
// Rays beyond 90 degrees are fine for LiftToRay/Project (not for LiftToPlane). Both directions are
// limited to theta <= max_theta(): the first angle where d(theta_d)/d(theta) reaches 0, beyond
// which the model is not invertible.

#include <Eigen/Core>

#include "mdevio/frontend/camera_model.h"

namespace mdevio {

class EquidistantCamera final : public CameraModel {
 public:
  // Throws std::invalid_argument (via config.Validate()) for bad values.
  explicit EquidistantCamera(const CameraConfig& config);

  bool LiftToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_c) const override;
  bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* pixel) const override;

  // theta -> theta_d, with optional derivative.
  double DistortAngle(double theta, double* d_thetad_d_theta = nullptr) const;
  // Inverse of DistortAngle to kLiftTolerance by Newton's method; false outside [0, max_theta].
  bool UndistortAngle(double theta_d, double* theta) const;

  double max_theta() const { return max_theta_; }  // rad

 private:
  double k1_, k2_, k3_, k4_;
  double max_theta_;
  double max_theta_d_;
};

}  // namespace mdevio
