#include "mdevio/simulator/imu_simulator.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace mdevio::sim {

std::vector<SimulatedImuSample> SimulateImu(const Trajectory& trajectory, const ImuOptions& o) {
  if (!(o.rate_hz > 0)) throw std::invalid_argument("SimulateImu: rate_hz must be positive");
  if (o.acc_n < 0 || o.gyr_n < 0 || o.acc_w < 0 || o.gyr_w < 0) {
    throw std::invalid_argument("SimulateImu: noise densities must be non-negative");
  }
  const double dt = 1.0 / o.rate_hz;
  const long n = static_cast<long>(std::floor(trajectory.duration_s() * o.rate_hz + 1e-9)) + 1;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto gauss3 = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)); };
  const double sa = o.acc_n / std::sqrt(dt), sg = o.gyr_n / std::sqrt(dt);
  const double swa = o.acc_w * std::sqrt(dt), swg = o.gyr_w * std::sqrt(dt);
  std::vector<SimulatedImuSample> out;
  out.reserve(static_cast<size_t>(n));
  Eigen::Vector3d ba = o.ba0, bg = o.bg0;
  for (long k = 0; k < n; ++k) {
    SimulatedImuSample s;
    s.t_s = static_cast<double>(k) * dt;
    s.truth = trajectory.Evaluate(s.t_s);
    s.ba = ba;
    s.bg = bg;
    const Eigen::Matrix3d R_w_b = s.truth.q_w_b.toRotationMatrix();
    s.acc = R_w_b.transpose() * (s.truth.a_w - o.g_w) + ba;
    s.gyr = s.truth.w_b + bg;
    if (o.add_noise) {
      s.acc += sa * gauss3();
      s.gyr += sg * gauss3();
      ba += swa * gauss3();
      bg += swg * gauss3();
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace mdevio::sim
