#include "mdevio/simulator/parametric_trajectory.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mdevio::sim {

void Channel::Evaluate(double t_s, double* f, double* d1, double* d2) const {
  double s = 0, s1 = 0, s2 = 0;
  for (const Sinusoid& q : sinusoids) {
    const double w = 2.0 * M_PI * q.freq_hz;
    const double arg = w * t_s + q.phase_rad;
    s += q.amplitude * std::sin(arg);
    s1 += q.amplitude * w * std::cos(arg);
    s2 -= q.amplitude * w * w * std::sin(arg);
  }
  // Envelope: product rule on e(t) s(t).
  double e = 1, e1 = 0, e2 = 0;
  if (envelope.level0 != 1.0) {
    const double len = envelope.t_end_s - envelope.t_begin_s;
    const double x = len > 0 ? (t_s - envelope.t_begin_s) / len : 1.0;
    const double k = 1.0 - envelope.level0;
    if (x <= 0) {
      e = envelope.level0;
    } else if (x < 1) {
      e = envelope.level0 + k * x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
      e1 = k * 30.0 * x * x * (1.0 - x) * (1.0 - x) / len;
      e2 = k * 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (len * len);
    }
  }
  double v = offset + rate * t_s + e * s;
  double v1 = rate + e1 * s + e * s1;
  double v2 = e2 * s + 2.0 * e1 * s1 + e * s2;
  if (spline) {
    double b1 = 0, b2 = 0;
    v += spline->Evaluate(t_s, &b1, &b2);
    v1 += b1;
    v2 += b2;
  }
  *f = v;
  *d1 = v1;
  *d2 = v2;
}

Eigen::Matrix3d DefaultMount() {
  Eigen::Matrix3d R_v_b;
  // columns: body x = up, body y = right (-y_v), body z = forward.
  R_v_b.col(0) = Eigen::Vector3d(0, 0, 1);
  R_v_b.col(1) = Eigen::Vector3d(0, -1, 0);
  R_v_b.col(2) = Eigen::Vector3d(1, 0, 0);
  return R_v_b;
}

ParametricTrajectory::ParametricTrajectory(ParametricTrajectoryConfig config) : config_(std::move(config)) {
  if (!(config_.duration_s > 0)) throw std::invalid_argument("ParametricTrajectory: duration must be positive");
  const Eigen::Matrix3d& R = config_.R_v_b;
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-9 || R.determinant() < 0) {
    throw std::invalid_argument("ParametricTrajectory: R_v_b is not a rotation");
  }
}

TrajectoryState ParametricTrajectory::Evaluate(double t) const {
  TrajectoryState s;
  s.t_s = t;
  double p[3], v[3], a[3];
  config_.x.Evaluate(t, &p[0], &v[0], &a[0]);
  config_.y.Evaluate(t, &p[1], &v[1], &a[1]);
  config_.z.Evaluate(t, &p[2], &v[2], &a[2]);
  s.p_w_b = Eigen::Vector3d(p[0], p[1], p[2]);
  s.v_w = Eigen::Vector3d(v[0], v[1], v[2]);
  s.a_w = Eigen::Vector3d(a[0], a[1], a[2]);
  double yaw, yaw1, yaw2, pitch, pitch1, pitch2, roll, roll1, roll2;
  config_.yaw.Evaluate(t, &yaw, &yaw1, &yaw2);
  config_.pitch.Evaluate(t, &pitch, &pitch1, &pitch2);
  config_.roll.Evaluate(t, &roll, &roll1, &roll2);
  if (config_.yaw_from_velocity) {
    const double sp2 = v[0] * v[0] + v[1] * v[1];
    if (sp2 < 1e-12) throw std::runtime_error("ParametricTrajectory: heading undefined at zero horizontal speed");
    yaw += std::atan2(v[1], v[0]);
    yaw1 += (v[0] * a[1] - v[1] * a[0]) / sp2;
  }
  const Eigen::Matrix3d R_w_v = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
  // ZYX Euler rates -> angular velocity in the vehicle frame.
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch), cp = std::cos(pitch);
  const Eigen::Vector3d w_v(roll1 - yaw1 * sp, pitch1 * cr + yaw1 * cp * sr, -pitch1 * sr + yaw1 * cp * cr);
  s.q_w_b = Eigen::Quaterniond(R_w_v * config_.R_v_b).normalized();
  s.w_b = config_.R_v_b.transpose() * w_v;
  return s;
}

Eigen::Vector3d YawPitchRoll(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  return Eigen::Vector3d(yaw, pitch, roll);
}

}  // namespace mdevio::sim
