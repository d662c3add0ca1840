// Synthetic initialization data for the backend_init tests: an analytic body
// trajectory with IMU from its exact derivatives (200 Hz, EuRoC-like white noise,
// constant gyro bias), frames at 10 Hz, landmarks in front of the camera, a
// non-identity camera-IMU extrinsic and 0.5 px observation noise at focal 460.
#pragma once

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/backend/initializer.h"
#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/factors/so3.h"

namespace mdevio::test {

struct ScenarioOptions {
  int num_frames = 10;
  int64_t frame_period_ns = 100'000'000;  // 10 Hz
  int64_t imu_period_ns = 5'000'000;      // 200 Hz
  int num_landmarks = 150;
  double focal_px = 460.0;
  double pixel_sigma_px = 0.5;
  bool imu_noise = true;
  Eigen::Vector3d gyro_bias{0.003, -0.002, 0.004};  // rad/s
  bool pure_rotation = false;  // camera only rotates (no parallax from translation)
  bool stationary = false;     // neither rotates nor translates
  unsigned seed = 1;
};

// p(t) and R(t) = R0 Exp(phi(t)); body rate Jr(phi) phi', acceleration exact.
struct ScenarioTrajectory {
  double amplitude = 1.0;  // 0: pure rotation
  double rot_amplitude = 1.0;
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();

  Eigen::Vector3d Position(double t) const {
    return amplitude * Eigen::Vector3d(0.6 * std::sin(2.5 * t) + 0.5 * t,
                                       0.4 * std::sin(3.1 * t + 0.5),
                                       0.25 * std::sin(2.7 * t + 1.0));
  }
  Eigen::Vector3d Velocity(double t) const {
    return amplitude * Eigen::Vector3d(1.5 * std::cos(2.5 * t) + 0.5,
                                       1.24 * std::cos(3.1 * t + 0.5),
                                       0.675 * std::cos(2.7 * t + 1.0));
  }
  Eigen::Vector3d Acceleration(double t) const {
    return amplitude * Eigen::Vector3d(-3.75 * std::sin(2.5 * t),
                                       -3.844 * std::sin(3.1 * t + 0.5),
                                       -1.8225 * std::sin(2.7 * t + 1.0));
  }
  Eigen::Vector3d Phi(double t) const {
    return rot_amplitude * Eigen::Vector3d(0.15 * std::sin(1.9 * t), 0.2 * std::sin(2.3 * t + 0.3),
                                           0.25 * std::sin(1.7 * t + 0.7));
  }
  Eigen::Vector3d PhiDot(double t) const {
    return rot_amplitude * Eigen::Vector3d(0.285 * std::cos(1.9 * t),
                                           0.46 * std::cos(2.3 * t + 0.3),
                                           0.425 * std::cos(1.7 * t + 0.7));
  }
  Eigen::Matrix3d Rotation(double t) const {
    return R0 * ExpQ(Phi(t)).toRotationMatrix();
  }
  Eigen::Vector3d BodyRate(double t) const { return RightJacobian(Phi(t)) * PhiDot(t); }
};

struct Scenario {
  std::vector<backend::InitFrame> frames;
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();
  std::vector<ImuState> truth;              // per frame, world z up
  std::vector<Eigen::Isometry3d> T_w_c;     // true camera poses
  std::map<int64_t, Eigen::Vector3d> points_w;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  ImuNoiseParams noise;
};

inline Scenario MakeScenario(const ScenarioOptions& opt) {
  std::mt19937 rng(opt.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Scenario sc;
  sc.gyro_bias = opt.gyro_bias;

  ScenarioTrajectory traj;
  if (opt.pure_rotation) {
    traj.amplitude = 0.0;
    traj.rot_amplitude = 1.2;  // enough rotation for > 30 px raw parallax
  }
  if (opt.stationary) {
    traj.amplitude = 0.0;
    traj.rot_amplitude = 0.0;
  }
  // Seed-dependent heading and phase so seeds differ in more than noise.
  const double t_offset = 0.37 * opt.seed;
  traj.R0 = Eigen::AngleAxisd(0.7 * opt.seed, Eigen::Vector3d::UnitZ()).toRotationMatrix();

  // Camera looks along body x, slightly tilted: a non-identity, non-axis-aligned extrinsic.
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  R_b_c = R_b_c * Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  sc.T_b_c.linear() = R_b_c;
  sc.T_b_c.translation() = Eigen::Vector3d(0.05, 0.04, -0.02);

  const Eigen::Vector3d g_w = sc.noise.gravity_w;
  const int64_t t_end = opt.frame_period_ns * (opt.num_frames - 1);
  const double dt_imu = 1e-9 * static_cast<double>(opt.imu_period_ns);
  std::vector<ImuSample> imu;
  for (int64_t t = 0; t <= t_end; t += opt.imu_period_ns) {
    const double ts = t_offset + 1e-9 * static_cast<double>(t);
    ImuSample s;
    s.t_ns = t;
    s.acc = traj.Rotation(ts).transpose() * (traj.Acceleration(ts) - g_w);
    s.gyr = traj.BodyRate(ts) + opt.gyro_bias;
    if (opt.imu_noise) {
      for (int a = 0; a < 3; ++a) {
        s.acc(a) += sc.noise.acc_n / std::sqrt(dt_imu) * gauss(rng);
        s.gyr(a) += sc.noise.gyr_n / std::sqrt(dt_imu) * gauss(rng);
      }
    }
    imu.push_back(s);
  }

  for (int k = 0; k < opt.num_frames; ++k) {
    const double ts = t_offset + 1e-9 * static_cast<double>(k * opt.frame_period_ns);
    ImuState st;
    st.p_w_b = traj.Position(ts);
    st.q_w_b = Eigen::Quaterniond(traj.Rotation(ts));
    st.v_w = traj.Velocity(ts);
    st.bg = opt.gyro_bias;
    sc.truth.push_back(st);
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    T_w_b.linear() = traj.Rotation(ts);
    T_w_b.translation() = st.p_w_b;
    sc.T_w_c.push_back(T_w_b * sc.T_b_c);
  }

  // Landmarks in front of the middle camera, 3-10 m deep, across the field of view.
  const Eigen::Isometry3d& T_w_cm = sc.T_w_c[opt.num_frames / 2];
  std::uniform_real_distribution<double> depth(3.0, 10.0);
  for (int i = 0; i < opt.num_landmarks; ++i) {
    const double z = depth(rng);
    sc.points_w[i] = T_w_cm * Eigen::Vector3d(0.8 * uni(rng) * z, 0.6 * uni(rng) * z, z);
  }

  const double sigma = opt.pixel_sigma_px / opt.focal_px;
  for (int k = 0; k < opt.num_frames; ++k) {
    backend::InitFrame f;
    f.t_ns = k * opt.frame_period_ns;
    const Eigen::Isometry3d T_c_w = sc.T_w_c[k].inverse();
    for (const auto& [id, p_w] : sc.points_w) {
      const Eigen::Vector3d p_c = T_c_w * p_w;
      if (!(p_c.z() > 0.3)) continue;
      Eigen::Vector2d uv = p_c.head<2>() / p_c.z();
      if (std::abs(uv.x()) > 0.85 || std::abs(uv.y()) > 0.65) continue;
      uv += sigma * Eigen::Vector2d(gauss(rng), gauss(rng));
      f.features[id] = Eigen::Vector3d(uv.x(), uv.y(), 1.0);
    }
    if (k > 0) {
      f.imu_from_prev = std::make_shared<ImuPreintegration>(
          IntegrateImuInterval(imu, (k - 1) * opt.frame_period_ns, k * opt.frame_period_ns,
                               sc.noise, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    }
    sc.frames.push_back(std::move(f));
  }
  return sc;
}

// Angle between two vectors, degrees.
inline double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

}  // namespace mdevio::test
