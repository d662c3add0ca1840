#include "mdevio/frontend/pinhole_radtan_camera.h"

#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace mdevio {
namespace {

double Coefficient(const CameraConfig& c, std::size_t i) {
  return c.distortion.size() > i ? c.distortion[i] : 0.0;
}

// Smallest u = r^2 > 0 with d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 u + 5 k2 u^2 = 0.
double MonotonicRadius2(double k1, double k2) {
  const double inf = std::numeric_limits<double>::infinity();
  const double a = 5.0 * k2, b = 3.0 * k1, c = 1.0;
  if (std::abs(a) < 1e-300) return b < 0.0 ? -c / b : inf;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return inf;
  const double sq = std::sqrt(disc);
  double best = inf;
  for (double u : {(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)}) {
    if (u > 0.0 && u < best) best = u;
  }
  return best;
}

}  // namespace

PinholeRadtanCamera::PinholeRadtanCamera(const CameraConfig& config)
    : CameraModel((config.Validate(), config)),
      k1_(Coefficient(config, 0)),
      k2_(Coefficient(config, 1)),
      p1_(Coefficient(config, 2)),
      p2_(Coefficient(config, 3)),
      max_r2_(MonotonicRadius2(k1_, k2_)) {}

Eigen::Vector2d PinholeRadtanCamera::Distort(const Eigen::Vector2d& xy,
                                             Eigen::Matrix2d* d_xyd_d_xy) const {
  const double x = xy.x(), y = xy.y();
  const double x2 = x * x, y2 = y * y, xy2 = 2.0 * x * y, r2 = x2 + y2;
  const double radial = 1.0 + r2 * (k1_ + k2_ * r2);
  Eigen::Vector2d out(x * radial + p1_ * xy2 + p2_ * (r2 + 2.0 * x2),
                      y * radial + p1_ * (r2 + 2.0 * y2) + p2_ * xy2);
  if (d_xyd_d_xy != nullptr) {
    const double d_radial_d_r2 = k1_ + 2.0 * k2_ * r2;
    // d r2 / dx = 2x, d r2 / dy = 2y.
    (*d_xyd_d_xy)(0, 0) = radial + x * d_radial_d_r2 * 2.0 * x + 2.0 * p1_ * y + 6.0 * p2_ * x;
    (*d_xyd_d_xy)(0, 1) = x * d_radial_d_r2 * 2.0 * y + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*d_xyd_d_xy)(1, 0) = y * d_radial_d_r2 * 2.0 * x + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*d_xyd_d_xy)(1, 1) = radial + y * d_radial_d_r2 * 2.0 * y + 6.0 * p1_ * y + 2.0 * p2_ * x;
  }
  return out;
}

bool PinholeRadtanCamera::Undistort(const Eigen::Vector2d& xy_d, Eigen::Vector2d* xy) const {
  constexpr int kMaxIterations = 50;
  Eigen::Vector2d x = xy_d;
  Eigen::Matrix2d J;
  Eigen::Vector2d f = Distort(x, &J) - xy_d;
  double err = f.norm();
  for (int it = 0; it < kMaxIterations && err > 1e-3 * kLiftTolerance; ++it) {
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    Eigen::Vector2d step = J.inverse() * f;
    // Halve the step until it reduces the residual: guards against overshoot at strong distortion.
    bool improved = false;
    for (int h = 0; h < 30; ++h) {
      const Eigen::Vector2d x_new = x - step;
      Eigen::Matrix2d J_new;
      const Eigen::Vector2d f_new = Distort(x_new, &J_new) - xy_d;
      const double err_new = f_new.norm();
      if (err_new < err) {
        x = x_new;
        f = f_new;
        J = J_new;
        err = err_new;
        improved = true;
        break;
      }
      step *= 0.5;
    }
    if (!improved) break;  // at the floating-point floor
  }
  if (!(err <= kLiftTolerance) || !(x.squaredNorm() <= max_r2_)) return false;
  *xy = x;
  return true;
}

bool PinholeRadtanCamera::LiftToPlane(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const {
  const CameraConfig& c = config();
  const Eigen::Vector2d xy_d((pixel.x() - c.cx) / c.fx, (pixel.y() - c.cy) / c.fy);
  return Undistort(xy_d, xy);
}

bool PinholeRadtanCamera::LiftToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_c) const {
  Eigen::Vector2d xy;
  if (!LiftToPlane(pixel, &xy)) return false;
  *ray_c = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
  return true;
}

bool PinholeRadtanCamera::Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* pixel) const {
  if (!(p_c.z() > 0.0)) return false;
  const Eigen::Vector2d xy = p_c.head<2>() / p_c.z();
  if (!(xy.squaredNorm() <= max_r2_)) return false;
  const Eigen::Vector2d xy_d = Distort(xy);
  const CameraConfig& c = config();
  *pixel = Eigen::Vector2d(c.fx * xy_d.x() + c.cx, c.fy * xy_d.y() + c.cy);
  return true;
}

}  // namespace mdevio
