// IMU simulation: noise-free samples preintegrated from the ground-truth initial state
// reproduce the ground truth (issue 3: within 1 cm over 5 s); the noise is discretized as
// stated (sample std = density / sqrt(dt), bias steps std = density_w * sqrt(dt)).
#include <cmath>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/simulator/euroc_trajectory.h"
#include "mdevio/simulator/imu_simulator.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::sim {
namespace {

using Eigen::Vector3d;

struct DeadReckoningError {
  double position_m = 0, rotation_deg = 0, velocity_mps = 0;
};

// Preintegrates [0, 5 s] in one interval with the project's ImuPreintegration (midpoint) and
// predicts the final state from the true initial state and the true (constant) biases.
DeadReckoningError DeadReckon(const Trajectory& traj, double t0, double seconds) {
  ImuOptions o;
  o.add_noise = false;
  const std::vector<SimulatedImuSample> imu = SimulateImu(traj, o);
  const size_t k0 = static_cast<size_t>(std::llround(t0 * o.rate_hz));
  const size_t k1 = k0 + static_cast<size_t>(std::llround(seconds * o.rate_hz));
  EXPECT_LT(k1, imu.size());
  ImuNoiseParams noise;
  ImuPreintegration pre(noise, imu[k0].acc, imu[k0].gyr, o.ba0, o.bg0);
  for (size_t k = k0 + 1; k <= k1; ++k) pre.Integrate(imu[k].t_s - imu[k - 1].t_s, imu[k].acc, imu[k].gyr);
  ImuState s0;
  s0.p_w_b = imu[k0].truth.p_w_b;
  s0.q_w_b = imu[k0].truth.q_w_b;
  s0.v_w = imu[k0].truth.v_w;
  s0.ba = o.ba0;
  s0.bg = o.bg0;
  const ImuState s1 = pre.Predict(s0);
  const TrajectoryState& truth = imu[k1].truth;
  DeadReckoningError e;
  e.position_m = (s1.p_w_b - truth.p_w_b).norm();
  e.velocity_mps = (s1.v_w - truth.v_w).norm();
  e.rotation_deg = Eigen::AngleAxisd(s1.q_w_b.inverse() * truth.q_w_b).angle() * 180 / M_PI;
  return e;
}

TEST(ImuSimulator, NoiseFreePreintegrationReproducesGroundTruthOver5s) {
  for (const char* name : {"rich_handheld", "lowtex_corridor", "ground_street", "blank_walls", "gentle_start"}) {
    const Scenario s = MakeSuiteScenario(name);
    for (double t0 : {0.0, 10.0}) {
      const DeadReckoningError e = DeadReckon(*s.trajectory, t0, 5.0);
      EXPECT_LT(e.position_m, 0.01) << name << " from t0 = " << t0;
      EXPECT_LT(e.rotation_deg, 0.05) << name << " from t0 = " << t0;
      RecordProperty(std::string(name) + "_t" + std::to_string(static_cast<int>(t0)) + "_pos_mm",
                     std::to_string(1e3 * e.position_m));
    }
  }
}

TEST(ImuSimulator, AggressiveMotionStaysWithinMidpointIntegrationError) {
  // fast_stairwell reaches ~4 rad/s and ~10 m/s^2; midpoint integration at 200 Hz still
  // dead-reckons 5 s to within 1 cm here because the motion is smooth.
  const Scenario s = MakeSuiteScenario("fast_stairwell");
  const DeadReckoningError e = DeadReckon(*s.trajectory, 2.0, 5.0);
  EXPECT_LT(e.position_m, 0.01);
  EXPECT_LT(e.rotation_deg, 0.1);
}

TEST(ImuSimulator, RealMavMotionDeadReckonsWithin1cm) {
  const std::string path = std::string(MDEVIO_SHARED_DATA) + "/trajectories/euroc/V1_02_medium.txt";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "reference data not found: " << path;
  EurocTrajectoryOptions eo;
  eo.duration_s = 40;
  const auto traj = FitEurocTrajectory(path, eo);
  for (double t0 : {5.0, 20.0, 30.0}) {
    const DeadReckoningError e = DeadReckon(*traj, t0, 5.0);
    EXPECT_LT(e.position_m, 0.01) << "t0 = " << t0;
    EXPECT_LT(e.rotation_deg, 0.05) << "t0 = " << t0;
  }
}

// Stationary body, tilted: the accelerometer measures R^T (0, 0, +9.81) plus bias.
class Static : public Trajectory {
 public:
  TrajectoryState Evaluate(double t) const override {
    TrajectoryState s;
    s.t_s = t;
    s.p_w_b = Vector3d(1, 2, 3);
    s.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Vector3d(1, 2, 0.5).normalized()));
    return s;
  }
  double duration_s() const override { return 200.0; }
};

TEST(ImuSimulator, NoiseIsDiscretizedFromContinuousDensities) {
  ImuOptions o;
  o.seed = 3;
  const Static traj;
  const std::vector<SimulatedImuSample> imu = SimulateImu(traj, o);
  ASSERT_EQ(imu.size(), 40001u);
  const double dt = 1.0 / o.rate_hz;
  const Vector3d f_b = traj.Evaluate(0).q_w_b.inverse() * Vector3d(0, 0, 9.81);
  double sa = 0, sg = 0, swa = 0, swg = 0;
  const size_t n = imu.size();
  for (size_t k = 0; k < n; ++k) {
    sa += (imu[k].acc - f_b - imu[k].ba).squaredNorm();
    sg += (imu[k].gyr - imu[k].bg).squaredNorm();
    if (k + 1 < n) {
      swa += (imu[k + 1].ba - imu[k].ba).squaredNorm();
      swg += (imu[k + 1].bg - imu[k].bg).squaredNorm();
    }
  }
  // 3 * 40000 samples per statistic: the relative std of a sample std is ~1/sqrt(2 * 120000)
  // = 0.2 %, so 2 % is > 9 sigma yet catches a wrong sqrt(dt) (a factor 14). Measured (seed 3):
  // within 0.18 %; seeds 1003-30003: within 0.50 % (4x).
  EXPECT_NEAR(std::sqrt(sa / (3 * n)), o.acc_n / std::sqrt(dt), 0.02 * o.acc_n / std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(sg / (3 * n)), o.gyr_n / std::sqrt(dt), 0.02 * o.gyr_n / std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(swa / (3 * (n - 1))), o.acc_w * std::sqrt(dt), 0.02 * o.acc_w * std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(swg / (3 * (n - 1))), o.gyr_w * std::sqrt(dt), 0.02 * o.gyr_w * std::sqrt(dt));
  EXPECT_EQ((imu[0].ba - o.ba0).norm(), 0.0);
}

TEST(ImuSimulator, NoiseFreeStaticSpecificForceIsGravityReaction) {
  ImuOptions o;
  o.add_noise = false;
  const Static traj;
  const std::vector<SimulatedImuSample> imu = SimulateImu(traj, o);
  const Vector3d up_b = traj.Evaluate(0).q_w_b.inverse() * Vector3d::UnitZ();
  EXPECT_LT((imu[100].acc - o.ba0 - 9.81 * up_b).norm(), 1e-12);
  EXPECT_LT((imu[100].gyr - o.bg0).norm(), 1e-15);
  EXPECT_EQ(imu.back().ba, o.ba0);
}

TEST(ImuSimulator, SameSeedSameSamples) {
  ImuOptions o;
  const Static traj;
  const auto a = SimulateImu(traj, o), b = SimulateImu(traj, o);
  o.seed = 2;
  const auto c = SimulateImu(traj, o);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); k += 97) {
    EXPECT_EQ(a[k].acc, b[k].acc);
    EXPECT_EQ(a[k].gyr, b[k].gyr);
  }
  EXPECT_NE(a[5].acc, c[5].acc);
}

}  // namespace
}  // namespace mdevio::sim
