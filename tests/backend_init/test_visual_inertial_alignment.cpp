// Visual-inertial alignment from ground-truth (up-to-scale) camera poses: gyro
// bias, then velocities, gravity and scale; implausible inputs are rejected.
#include <gtest/gtest.h>

#include "init_test_scenario.h"
#include "mdevio/backend/visual_inertial_alignment.h"

namespace mdevio::backend {
namespace {

using test::MakeScenario;
using test::Scenario;
using test::ScenarioOptions;

std::vector<std::shared_ptr<ImuPreintegration>> Preintegrations(const Scenario& sc) {
  std::vector<std::shared_ptr<ImuPreintegration>> pre;
  for (const auto& f : sc.frames) pre.push_back(f.imu_from_prev);
  return pre;
}

// True camera poses in camera 0's frame with the translation divided by
// sfm_unit_m, as an SfM solution in arbitrary units would be.
std::vector<Eigen::Isometry3d> SfmLikePoses(const Scenario& sc, double sfm_unit_m) {
  std::vector<Eigen::Isometry3d> T_c0_c;
  const Eigen::Isometry3d T_c0_w = sc.T_w_c[0].inverse();
  for (const auto& T_w_c : sc.T_w_c) {
    Eigen::Isometry3d T = T_c0_w * T_w_c;
    T.translation() /= sfm_unit_m;
    T_c0_c.push_back(T);
  }
  return T_c0_c;
}

std::vector<Eigen::Quaterniond> BodyOrientationsInC0(const Scenario& sc) {
  std::vector<Eigen::Quaterniond> q;
  const Eigen::Quaterniond q_c0_w(sc.T_w_c[0].linear().transpose());
  for (const auto& st : sc.truth) q.push_back(q_c0_w * st.q_w_b);
  return q;
}

TEST(EstimateGyroBias, ExactImuGivesTheBias) {
  ScenarioOptions so;
  so.imu_noise = false;
  const Scenario sc = MakeScenario(so);
  auto pre = Preintegrations(sc);
  const GyroBiasResult r = EstimateGyroBias(BodyOrientationsInC0(sc), pre, InitializerOptions{});
  ASSERT_TRUE(r.success) << r.failure_reason;
  // Only midpoint discretization separates the IMU from the truth.
  EXPECT_LT((r.bg - sc.gyro_bias).norm(), 2e-5) << r.bg.transpose();
  EXPECT_LT(r.rotation_rms_rad, 1e-5);
  // The preintegrations were re-propagated about the estimate.
  for (size_t k = 1; k < pre.size(); ++k) {
    EXPECT_EQ(pre[k]->bg_lin(), r.bg);
    EXPECT_EQ(pre[k]->ba_lin(), Eigen::Vector3d::Zero());
  }
}

// With EuRoC white noise, the bias from 9 intervals of 0.1 s has a standard
// deviation of about gyr_n / sqrt(0.9 s) = 1.8e-4 rad/s per axis, so 1e-3 on the norm is
// 5.5 sigma of a chi(3). Measured 0.9e-4-3.6e-4 over seeds 1-5; seeds 1-10: worst 3.6e-4.
TEST(EstimateGyroBias, NoisyImuWithinTolerance) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    ScenarioOptions so;
    so.seed = seed;
    const Scenario sc = MakeScenario(so);
    const GyroBiasResult r =
        EstimateGyroBias(BodyOrientationsInC0(sc), Preintegrations(sc), InitializerOptions{});
    ASSERT_TRUE(r.success) << r.failure_reason;
    EXPECT_LT((r.bg - sc.gyro_bias).norm(), 1e-3) << "seed " << seed << ": " << r.bg.transpose();
  }
}

TEST(AlignVisualInertial, RecoversScaleGravityVelocity) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    ScenarioOptions so;
    so.seed = seed;
    const Scenario sc = MakeScenario(so);
    const double unit_m = 0.37;  // SfM unit: scale should come out as 0.37
    const AlignmentResult r = AlignVisualInertial(SfmLikePoses(sc, unit_m), sc.T_b_c,
                                                  Preintegrations(sc), InitializerOptions{});
    ASSERT_TRUE(r.success) << r.failure_reason;
    const Eigen::Matrix3d R_c0_w = sc.T_w_c[0].linear().transpose();
    const Eigen::Vector3d g_c0_true = R_c0_w * sc.noise.gravity_w;
    // Measured over seeds 1-5 (and 1-10): scale <= 0.145%, gravity <= 0.040 deg, |g| linear
    // within 0.006 (0.006), bg <= 3.6e-4, velocity <= 0.0033 m/s, residual <= 5e-5.
    EXPECT_LT(std::abs(r.scale / unit_m - 1.0), 0.01) << r.scale;
    EXPECT_LT(test::AngleDeg(r.gravity_c0, g_c0_true), 0.5);
    EXPECT_NEAR(r.gravity_c0.norm(), 9.81, 1e-9);
    EXPECT_LT(std::abs(r.gravity_c0_linear.norm() - 9.81), 0.5);
    EXPECT_LT((r.bg - sc.gyro_bias).norm(), 1e-3);
    double max_v_err = 0.0;
    for (size_t k = 0; k < sc.truth.size(); ++k) {
      max_v_err = std::max(max_v_err, (r.v_c0_b[k] - R_c0_w * sc.truth[k].v_w).norm());
    }
    EXPECT_LT(max_v_err, 0.02);  // m/s (measured <= 0.004)
    EXPECT_LT(r.residual_rms, 1e-3);  // measured <= 5e-5
    std::printf("seed %u: scale err %.3f%%, gravity err %.3f deg, |g| linear %.3f, bg err %.2e, "
                "max v err %.4f m/s, residual rms %.2e\n",
                seed, 100.0 * std::abs(r.scale / unit_m - 1.0),
                test::AngleDeg(r.gravity_c0, g_c0_true), r.gravity_c0_linear.norm(),
                (r.bg - sc.gyro_bias).norm(), max_v_err, r.residual_rms);
  }
}

TEST(AlignVisualInertial, RejectsMirroredTrajectory) {
  ScenarioOptions so;
  const Scenario sc = MakeScenario(so);
  auto poses = SfmLikePoses(sc, 0.5);
  for (auto& T : poses) T.translation() = -T.translation();  // a scale of -1
  const AlignmentResult r =
      AlignVisualInertial(poses, sc.T_b_c, Preintegrations(sc), InitializerOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.failure_reason.empty());
  std::printf("mirrored: %s\n", r.failure_reason.c_str());
}

TEST(AlignVisualInertial, RejectsImuFromAnotherMotion) {
  ScenarioOptions so;
  const Scenario sc = MakeScenario(so);
  so.seed = 3;
  const Scenario other = MakeScenario(so);
  const AlignmentResult r = AlignVisualInertial(SfmLikePoses(sc, 0.5), sc.T_b_c,
                                                Preintegrations(other), InitializerOptions{});
  EXPECT_FALSE(r.success);
  std::printf("other motion: %s\n", r.failure_reason.c_str());
}

// Rotations agree with the IMU (the gyro step passes) but the visual
// translations belong to another motion: gravity or residual checks must fire.
TEST(AlignVisualInertial, RejectsTranslationFromAnotherMotion) {
  ScenarioOptions so;
  const Scenario sc = MakeScenario(so);
  so.seed = 3;
  const Scenario other = MakeScenario(so);
  auto poses = SfmLikePoses(sc, 0.5);
  const auto other_poses = SfmLikePoses(other, 0.5);
  for (size_t k = 0; k < poses.size(); ++k) {
    poses[k].translation() = other_poses[k].translation();
  }
  const AlignmentResult r =
      AlignVisualInertial(poses, sc.T_b_c, Preintegrations(sc), InitializerOptions{});
  EXPECT_LT((r.bg - sc.gyro_bias).norm(), 1e-3);  // the gyro step itself succeeded
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.failure_reason.find("|g|") != std::string::npos ||
              r.failure_reason.find("residual") != std::string::npos ||
              r.failure_reason.find("scale") != std::string::npos)
      << r.failure_reason;
  std::printf("other translation: %s\n", r.failure_reason.c_str());
}

TEST(AlignVisualInertial, BadInputsThrow) {
  ScenarioOptions so;
  const Scenario sc = MakeScenario(so);
  auto pre = Preintegrations(sc);
  auto poses = SfmLikePoses(sc, 1.0);
  poses.pop_back();
  try {
    AlignVisualInertial(poses, sc.T_b_c, pre, InitializerOptions{});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("preintegrations"), std::string::npos) << e.what();
  }
  poses = SfmLikePoses(sc, 1.0);
  pre[4] = nullptr;
  try {
    AlignVisualInertial(poses, sc.T_b_c, pre, InitializerOptions{});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("preintegration 4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EstimateGyroBias({Eigen::Quaterniond::Identity()}, {nullptr}, InitializerOptions{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace mdevio::backend
