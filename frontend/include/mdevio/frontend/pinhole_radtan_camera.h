#pragma once
// Pinhole camera with radial-tangential distortion (k1 k2 p1 p2), the model of EuRoC's sensor.yaml
// and OpenCV's projectPoints with four coefficients. On the normalized plane, r2 = x^2 + y^2:
//   x_d = x (1 + k1 r2 + k2 r2^2) + 2 p1 x y + p2 (r2 + 2 x^2)
//   y_d = y (1 + k1 r2 + k2 r2^2) + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy.
// Lift inverts the distortion with Newton's method on the 2x2 Jacobian (step halving if a step
// does not reduce the residual). Strong barrel distortion folds back beyond some radius; points
// beyond the first radius where d(r_d)/dr = 0 of the radial part are rejected both ways, so
// Project and Lift are inverse to each other wherever they succeed.

#include <Eigen/Core>

#include "mdevio/frontend/camera_model.h"

namespace mdevio {

class PinholeRadtanCamera final : public CameraModel {
 public:
  // Throws std::invalid_argument (via config.Validate()) for bad values.
  explicit PinholeRadtanCamera(const CameraConfig& config);

  bool LiftToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_c) const override;
  bool LiftToPlane(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const override;
  bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* pixel) const override;

  // Undistorted normalized point -> distorted normalized point, with optional Jacobian.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* d_xyd_d_xy = nullptr) const;
  // Inverse of Distort to kLiftTolerance; false if it does not converge or lands beyond the
  // invertible radius.
  bool Undistort(const Eigen::Vector2d& xy_d, Eigen::Vector2d* xy) const;

  // Squared radius on the normalized plane up to which the radial distortion is monotonic
  // (infinity if it is everywhere).
  double max_radius2() const { return max_r2_; }

 private:
  double k1_, k2_, p1_, p2_;
  double max_r2_;
};

}  // namespace mdevio
