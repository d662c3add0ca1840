// IMU samples from a trajectory's exact derivatives:
//   acc = R_w_b^T (a_w - g_w) + b_a + n_a,   gyr = w_b + b_g + n_g,
// with continuous-time noise densities discretized at the sample period dt:
//   white noise std = density / sqrt(dt), bias random-walk step std = density_w * sqrt(dt).
// The IMU frame is the body frame.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "mdevio/simulator/trajectory.h"

namespace mdevio::sim {

struct ImuOptions {
  double rate_hz = 200.0;
  // EuRoC ADIS16448-like densities.
  double acc_n = 2.0e-3;   // [m/s^2/sqrt(Hz)]
  double gyr_n = 1.7e-4;   // [rad/s/sqrt(Hz)]
  double acc_w = 3.0e-3;   // [m/s^3/sqrt(Hz)]
  double gyr_w = 1.9e-5;   // [rad/s^2/sqrt(Hz)]
  Eigen::Vector3d ba0 = Eigen::Vector3d(0.02, -0.03, 0.05);      // initial accel bias [m/s^2]
  Eigen::Vector3d bg0 = Eigen::Vector3d(0.001, -0.002, 0.0015);  // initial gyro bias [rad/s]
  bool add_noise = true;   // white noise and bias random walk; false: exact, constant bias
  Eigen::Vector3d g_w = Eigen::Vector3d(0, 0, -9.81);
  uint64_t seed = 1;
};

// One simulated sample with the truth behind it (the estimator's mdevio::ImuSample holds only
// the measurement, in int64 ns).
struct SimulatedImuSample {
  double t_s = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();
  TrajectoryState truth;
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();  // bias in effect for this sample
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
};

// Samples at t = k / rate_hz for k = 0 .. floor(duration * rate_hz).
std::vector<SimulatedImuSample> SimulateImu(const Trajectory& trajectory, const ImuOptions& options);

}  // namespace mdevio::sim
