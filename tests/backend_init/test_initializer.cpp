// End-to-end initialization on simulated data (issue 5): 10 frames at 10 Hz,
// 0.5 px noise at focal 460, EuRoC-like IMU noise, a constant gyro bias and a
// non-identity extrinsic. Scale error < 5% and gravity direction < 1 deg over
// several seeds; failure (not a wrong answer) without parallax or features;
// clear errors for malformed input.
#include <gtest/gtest.h>

#include <algorithm>

#include "init_test_scenario.h"
#include "mdevio/backend/initializer.h"

namespace mdevio::backend {
namespace {

using test::AngleDeg;
using test::MakeScenario;
using test::Scenario;
using test::ScenarioOptions;

// Expects std::invalid_argument whose message contains `needle`.
template <typename F>
void ExpectInvalidArgument(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument containing '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(VisualInertialInitializer, RecoversScaleAndGravityOverSeeds) {
  const VisualInertialInitializer init{InitializerOptions{}};
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    ScenarioOptions so;
    so.seed = seed;
    const Scenario sc = MakeScenario(so);
    const int N = so.num_frames;
    const InitResult r = init.Initialize(sc.frames, sc.T_b_c);
    ASSERT_TRUE(r.success) << r.failure_reason;
    ASSERT_EQ(static_cast<int>(r.states.size()), N);
    const int l = r.reference_frame;
    ASSERT_GE(l, 0);
    ASSERT_LT(l, N - 1);

    // Measured, seeds 1-5 (worst: seed 4): scale 2.56% (2.0x), gravity and tilt 0.40 deg (2.5x),
    // bg 2.0e-3 (1.5x), position 2.1% of the path (2.3x), velocity 0.044 m/s (2.3x), IMU
    // prediction < 0.1 mm, median point error 1.5% (3.4x). Seeds 6-10: better on every one.
    // Scale: the SfM unit is the camera baseline l -> newest.
    const double scale_true =
        (sc.T_w_c[N - 1].translation() - sc.T_w_c[l].translation()).norm();
    const double scale_err = std::abs(r.scale / scale_true - 1.0);
    EXPECT_LT(scale_err, 0.05);
    // Gravity in the SfM frame (camera l).
    const Eigen::Vector3d g_cl_true = sc.T_w_c[l].linear().transpose() * sc.noise.gravity_w;
    const double g_err_deg = AngleDeg(r.gravity_in_c0, g_cl_true);
    EXPECT_LT(g_err_deg, 1.0);

    // States: world z up, so gravity seen from each body matches the truth; the
    // yaw and origin of the world are a gauge, so compare in body 0's frame.
    const Eigen::Vector3d down(0, 0, -1);
    const Eigen::Matrix3d R0_est = r.states[0].q_w_b.toRotationMatrix();
    const Eigen::Matrix3d R0_true = sc.truth[0].q_w_b.toRotationMatrix();
    double max_tilt_deg = 0, max_p_err = 0, max_v_err = 0, path = 0;
    for (int k = 0; k < N; ++k) {
      const ImuState& e = r.states[k];
      const ImuState& t = sc.truth[k];
      max_tilt_deg = std::max(max_tilt_deg, AngleDeg(e.q_w_b.conjugate() * down,
                                                     t.q_w_b.conjugate() * down));
      const Eigen::Vector3d dp_e = R0_est.transpose() * (e.p_w_b - r.states[0].p_w_b);
      const Eigen::Vector3d dp_t = R0_true.transpose() * (t.p_w_b - sc.truth[0].p_w_b);
      max_p_err = std::max(max_p_err, (dp_e - dp_t).norm());
      max_v_err = std::max(max_v_err, (e.q_w_b.conjugate() * e.v_w - t.q_w_b.conjugate() * t.v_w).norm());
      if (k > 0) path += (t.p_w_b - sc.truth[k - 1].p_w_b).norm();
      EXPECT_EQ(e.ba, Eigen::Vector3d::Zero());
      // Limited by the SfM rotations (~0.05 deg over 0.9 s), not the gyro noise.
      EXPECT_LT((e.bg - sc.gyro_bias).norm(), 3e-3);
    }
    EXPECT_NEAR(r.states[0].p_w_b.norm(), 0.0, 1e-12);  // origin at body 0
    EXPECT_LT(max_tilt_deg, 1.0);
    EXPECT_LT(max_p_err, 0.05 * path);
    EXPECT_LT(max_v_err, 0.1);  // m/s

    // The output states agree with the (re-propagated) IMU in the z-up world.
    double max_pred_err = 0;
    for (int k = 1; k < N; ++k) {
      const ImuState pred = sc.frames[k].imu_from_prev->Predict(r.states[k - 1]);
      max_pred_err = std::max(max_pred_err, (pred.p_w_b - r.states[k].p_w_b).norm());
      EXPECT_EQ(sc.frames[k].imu_from_prev->bg_lin(), r.states[k - 1].bg);
    }
    EXPECT_LT(max_pred_err, 0.005);  // m over 0.1 s (refined: < 0.1 mm; linear only: ~5 mm)

    // Points (body-0 frame) and anchor depths, relative to their distance.
    std::vector<double> point_err, depth_err;
    for (const auto& [id, p_w] : r.points_w) {
      const Eigen::Vector3d e = R0_est.transpose() * (p_w - r.states[0].p_w_b);
      const Eigen::Vector3d t = R0_true.transpose() * (sc.points_w.at(id) - sc.truth[0].p_w_b);
      point_err.push_back((e - t).norm() / t.norm());
      int first = 0;
      while (sc.frames[first].features.count(id) == 0) ++first;
      const double z_true = (sc.T_w_c[first].inverse() * sc.points_w.at(id)).z();
      depth_err.push_back(std::abs(r.depth_in_first_camera_m.at(id) / z_true - 1.0));
    }
    ASSERT_GT(point_err.size(), 100u);
    std::sort(point_err.begin(), point_err.end());
    std::sort(depth_err.begin(), depth_err.end());
    EXPECT_LT(point_err[point_err.size() / 2], 0.05);
    EXPECT_LT(depth_err[depth_err.size() / 2], 0.05);

    const double scale_err_linear = std::abs(r.scale_linear / scale_true - 1.0);
    const double g_err_linear_deg = AngleDeg(r.gravity_in_c0_linear, g_cl_true);
    EXPECT_TRUE(r.refined) << r.refinement_report;
    std::printf("seed %u: linear alignment: scale err %.3f%%, gravity err %.3f deg; refinement: %s\n",
                seed, 100 * scale_err_linear, g_err_linear_deg, r.refinement_report.c_str());
    std::printf("seed %u: l=%d scale err %.3f%%, gravity err %.3f deg, max tilt %.3f deg, "
                "max pos err %.4f m / path %.2f m, max v err %.4f m/s, bg err %.1e, "
                "pred err %.4f m, median point err %.2f%%, SfM %.3f px, align rms %.1e\n",
                seed, l, 100 * scale_err, g_err_deg, max_tilt_deg, max_p_err, path, max_v_err,
                (r.states[0].bg - sc.gyro_bias).norm(), max_pred_err,
                100 * point_err[point_err.size() / 2], r.sfm_rms_px, r.alignment_rms);
  }
}

// Without the joint refinement the linear alignment alone is used: still a
// success, with looser accuracy (SfM noise enters through second differences;
// measured <= 5.0% scale and <= 0.96 deg gravity and tilt over these seeds, all at seed 4, 1.6x;
// seeds 6-10: <= 2.1% and 0.36 deg).
TEST(VisualInertialInitializer, LinearAlignmentOnly) {
  InitializerOptions opt;
  opt.refine_visual_inertial = false;
  const VisualInertialInitializer init(opt);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    ScenarioOptions so;
    so.seed = seed;
    const Scenario sc = MakeScenario(so);
    const InitResult r = init.Initialize(sc.frames, sc.T_b_c);
    ASSERT_TRUE(r.success) << r.failure_reason;
    EXPECT_FALSE(r.refined);
    EXPECT_NEAR(r.scale, r.scale_linear, 1e-9 * r.scale_linear);
    const int l = r.reference_frame, N = so.num_frames;
    const double scale_true =
        (sc.T_w_c[N - 1].translation() - sc.T_w_c[l].translation()).norm();
    EXPECT_LT(std::abs(r.scale / scale_true - 1.0), 0.08);
    const Eigen::Vector3d g_cl_true = sc.T_w_c[l].linear().transpose() * sc.noise.gravity_w;
    EXPECT_LT(AngleDeg(r.gravity_in_c0, g_cl_true), 1.5);
    // Body tilt of every state follows from gravity_in_c0 and the SfM rotations.
    for (int k = 0; k < N; ++k) {
      const Eigen::Vector3d down(0, 0, -1);
      EXPECT_LT(AngleDeg(r.states[k].q_w_b.conjugate() * down, sc.truth[k].q_w_b.conjugate() * down),
                1.5);
    }
  }
}

TEST(VisualInertialInitializer, FailsOnPureRotation) {
  ScenarioOptions so;
  so.pure_rotation = true;
  const Scenario sc = MakeScenario(so);
  const InitResult r = VisualInertialInitializer{InitializerOptions{}}.Initialize(sc.frames, sc.T_b_c);
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.states.empty());
  EXPECT_FALSE(r.failure_reason.empty());
  std::printf("pure rotation: %s\n", r.failure_reason.c_str());
}

TEST(VisualInertialInitializer, FailsWithoutParallax) {
  ScenarioOptions so;
  so.stationary = true;
  const Scenario sc = MakeScenario(so);
  const InitResult r = VisualInertialInitializer{InitializerOptions{}}.Initialize(sc.frames, sc.T_b_c);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.failure_reason.find("parallax"), std::string::npos) << r.failure_reason;
}

TEST(VisualInertialInitializer, FailsWithTooFewFeatures) {
  ScenarioOptions so;
  so.num_landmarks = 15;  // fewer than min_common_features = 20
  const Scenario sc = MakeScenario(so);
  const InitResult r = VisualInertialInitializer{InitializerOptions{}}.Initialize(sc.frames, sc.T_b_c);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.failure_reason.find("min_common_features"), std::string::npos) << r.failure_reason;
}

TEST(VisualInertialInitializer, FailsWithTooFewFrames) {
  ScenarioOptions so;
  so.num_frames = 3;
  const Scenario sc = MakeScenario(so);
  const InitResult r = VisualInertialInitializer{InitializerOptions{}}.Initialize(sc.frames, sc.T_b_c);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.failure_reason.find("min_frames"), std::string::npos) << r.failure_reason;
}

TEST(VisualInertialInitializer, BadInputsGiveClearErrors) {
  const ScenarioOptions so;
  const Scenario sc = MakeScenario(so);
  const VisualInertialInitializer init{InitializerOptions{}};

  auto frames = sc.frames;
  frames[3].imu_from_prev = nullptr;
  ExpectInvalidArgument([&] { init.Initialize(frames, sc.T_b_c); }, "frames[3].imu_from_prev is null");

  frames = sc.frames;
  frames[5].t_ns = frames[4].t_ns;
  ExpectInvalidArgument([&] { init.Initialize(frames, sc.T_b_c); }, "frames[5].t_ns");

  // A preintegration that does not span its frame interval (mismatched data).
  frames = sc.frames;
  frames[6].t_ns += 50'000'000;
  ExpectInvalidArgument([&] { init.Initialize(frames, sc.T_b_c); }, "frames[6].imu_from_prev covers");

  frames = sc.frames;
  frames[2].features.begin()->second.x() = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalidArgument([&] { init.Initialize(frames, sc.T_b_c); }, "frames[2].features[");

  Eigen::Isometry3d bad_extrinsic = sc.T_b_c;
  bad_extrinsic.linear() *= 1.1;
  ExpectInvalidArgument([&] { init.Initialize(sc.frames, bad_extrinsic); }, "T_b_c");

  InitializerOptions bad_options;
  bad_options.min_parallax_px = -3;
  ExpectInvalidArgument([&] { VisualInertialInitializer{bad_options}; }, "min_parallax_px");
}

}  // namespace
}  // namespace mdevio::backend
