#include "mdevio/frontend/equidistant_camera.h"

#include <cmath>

namespace mdevio {

EquidistantCamera::EquidistantCamera(const CameraConfig& config)
    : CameraModel((config.Validate(), config)),
      k1_(config.distortion.at(0)),
      k2_(config.distortion.at(1)),
      k3_(config.distortion.at(2)),
      k4_(config.distortion.at(3)) {
  // First zero of d(theta_d)/d(theta) in (0, pi]: coarse scan, then bisection.
  constexpr int kSteps = 4096;
  max_theta_ = M_PI;
  double prev = 0.0;
  for (int i = 1; i <= kSteps; ++i) {
    const double theta = M_PI * i / kSteps;
    double slope = 0.0;
    DistortAngle(theta, &slope);
    if (slope <= 0.0) {
      double lo = prev, hi = theta;
      for (int b = 0; b < 60; ++b) {
        const double mid = 0.5 * (lo + hi);
        DistortAngle(mid, &slope);
        (slope > 0.0 ? lo : hi) = mid;
      }
      max_theta_ = lo;
      break;
    }
    prev = theta;
  }
  max_theta_d_ = DistortAngle(max_theta_);
}

double EquidistantCamera::DistortAngle(double theta, double* d_thetad_d_theta) const {
  const double t2 = theta * theta;
  const double poly = 1.0 + t2 * (k1_ + t2 * (k2_ + t2 * (k3_ + t2 * k4_)));
  if (d_thetad_d_theta != nullptr) {
    *d_thetad_d_theta = 1.0 + t2 * (3.0 * k1_ + t2 * (5.0 * k2_ + t2 * (7.0 * k3_ + t2 * 9.0 * k4_)));
  }
  return theta * poly;
}

bool EquidistantCamera::UndistortAngle(double theta_d, double* theta) const {
  if (!(theta_d >= 0.0) || theta_d > max_theta_d_) return false;
  double t = theta_d;  // good start: the distortion is mild near the axis
  double err = 0.0;
  for (int it = 0; it < 50; ++it) {
    double slope = 0.0;
    const double f = DistortAngle(t, &slope) - theta_d;
    err = std::abs(f);
    if (err <= 1e-3 * kLiftTolerance || slope <= 0.0) break;
    double t_new = t - f / slope;
    // Stay inside the invertible range; Newton from the left of a concave section can overshoot.
    if (t_new > max_theta_) t_new = 0.5 * (t + max_theta_);
    if (t_new < 0.0) t_new = 0.5 * t;
    t = t_new;
  }
  if (!(err <= kLiftTolerance) || t < 0.0 || t > max_theta_) return false;
  *theta = t;
  return true;
}

bool EquidistantCamera::LiftToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_c) const {
  const CameraConfig& c = config();
  const Eigen::Vector2d xy_d((pixel.x() - c.cx) / c.fx, (pixel.y() - c.cy) / c.fy);
  const double theta_d = xy_d.norm();
  if (!std::isfinite(theta_d)) return false;
  if (theta_d < 1e-15) {
    *ray_c = Eigen::Vector3d::UnitZ();
    return true;
  }
  double theta = 0.0;
  if (!UndistortAngle(theta_d, &theta)) return false;
  const Eigen::Vector2d dir = xy_d / theta_d;
  *ray_c = Eigen::Vector3d(std::sin(theta) * dir.x(), std::sin(theta) * dir.y(), std::cos(theta));
  return true;
}

bool EquidistantCamera::Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* pixel) const {
  const double r_xy = p_c.head<2>().norm();
  if (!std::isfinite(r_xy) || !std::isfinite(p_c.z()) || (r_xy == 0.0 && !(p_c.z() > 0.0))) {
    return false;
  }
  const double theta = std::atan2(r_xy, p_c.z());
  if (theta > max_theta_) return false;
  Eigen::Vector2d xy_d;
  if (r_xy < 1e-12 * std::abs(p_c.z())) {
    xy_d = p_c.head<2>() / p_c.z();  // theta_d / r_xy -> 1 / z on the axis
  } else {
    xy_d = (DistortAngle(theta) / r_xy) * p_c.head<2>();
  }
  const CameraConfig& c = config();
  *pixel = Eigen::Vector2d(c.fx * xy_d.x() + c.cx, c.fy * xy_d.y() + c.cy);
  return true;
}

}  // namespace mdevio
