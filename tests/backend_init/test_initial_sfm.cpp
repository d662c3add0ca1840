// Vision-only SfM: five-point relative pose, DLT triangulation, PnP + bundle
// adjustment recover the window's camera poses up to a similarity.
#include <gtest/gtest.h>

#include <set>

#include <Eigen/Geometry>

#include "init_test_scenario.h"
#include "mdevio/backend/initial_sfm.h"

namespace mdevio::backend {
namespace {

using test::MakeScenario;
using test::Scenario;
using test::ScenarioOptions;

double RotationErrorDeg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle() * 180.0 / M_PI;
}

std::vector<FeatureObservations> Observations(const Scenario& sc) {
  std::vector<FeatureObservations> obs;
  for (const auto& f : sc.frames) obs.push_back(f.features);
  return obs;
}

TEST(TriangulateDlt, ExactOnNoiseFreeViews) {
  const Eigen::Vector3d p_w(0.4, -0.3, 5.0);
  std::vector<Eigen::Isometry3d> T_c_w;
  std::vector<Eigen::Vector3d> obs;
  for (int k = 0; k < 3; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d(0.2, 1, 0.1).normalized()).matrix();
    T.translation() = Eigen::Vector3d(-0.3 * k, 0.1 * k, 0.02 * k);
    const Eigen::Vector3d p_c = T * p_w;
    T_c_w.push_back(T);
    obs.push_back(p_c / p_c.z());
  }
  Eigen::Vector3d p_est;
  ASSERT_TRUE(TriangulateDlt(T_c_w, obs, &p_est));
  EXPECT_LT((p_est - p_w).norm(), 1e-9);
  // One view is not enough.
  EXPECT_FALSE(TriangulateDlt({T_c_w[0]}, {obs[0]}, &p_est));
}

TEST(EstimateRelativePose, RecoversRotationAndDirection) {
  ScenarioOptions so;
  so.pixel_sigma_px = 0.0;
  const Scenario sc = MakeScenario(so);
  InitializerOptions opt;
  const int last = so.num_frames - 1;
  const RelativePoseResult rel =
      EstimateRelativePose(sc.frames[0].features, sc.frames[last].features, opt);
  ASSERT_TRUE(rel.success) << rel.failure_reason;
  const Eigen::Isometry3d T_true = sc.T_w_c[0].inverse() * sc.T_w_c[last];
  // Noise-free correspondences: exact up to solver round-off.
  EXPECT_LT(RotationErrorDeg(rel.T_i_j.linear(), T_true.linear()), 1e-3);
  EXPECT_LT(test::AngleDeg(rel.T_i_j.translation(), T_true.translation()), 1e-2);
  EXPECT_NEAR(rel.T_i_j.translation().norm(), 1.0, 1e-12);
  EXPECT_GT(rel.rotation_compensated_parallax_px, opt.min_rotation_compensated_parallax_px);
}

TEST(EstimateRelativePose, RejectsPureRotation) {
  ScenarioOptions so;
  so.pure_rotation = true;
  const Scenario sc = MakeScenario(so);
  InitializerOptions opt;
  const int last = so.num_frames - 1;
  int common = 0;
  const double parallax = AverageParallaxPx(sc.frames[0].features, sc.frames[last].features,
                                            opt.focal_length_px, &common);
  // The raw parallax test alone would accept this pair ...
  ASSERT_GT(parallax, opt.min_parallax_px);
  ASSERT_GE(common, opt.min_common_features);
  // ... the rotation-compensated parallax does not.
  const RelativePoseResult rel =
      EstimateRelativePose(sc.frames[0].features, sc.frames[last].features, opt);
  EXPECT_FALSE(rel.success);
  EXPECT_FALSE(rel.failure_reason.empty());
}

TEST(EstimateRelativePose, TooFewCommonFeatures) {
  ScenarioOptions so;
  so.num_landmarks = 12;
  const Scenario sc = MakeScenario(so);
  const RelativePoseResult rel =
      EstimateRelativePose(sc.frames[0].features, sc.frames[9].features, InitializerOptions{});
  EXPECT_FALSE(rel.success);
  EXPECT_NE(rel.failure_reason.find("min_common_features"), std::string::npos)
      << rel.failure_reason;
}

// Full SfM on noisy observations for several seeds, reference frame l = 0. The
// similarity to the truth is the SfM gauge (camera l, unit = baseline l -> newest):
// positions agree to 1% of the path length (measured <= 0.5%), orientations to
// 0.2 deg (measured <= 0.07 deg), and a free Umeyama Sim(3) fit finds the same scale.
// Seeds 1-10: positions <= 0.63% (1.6x), rotations <= 0.068 deg, point RMS <= 1.9% (1.6x),
// point max <= 0.123 (1.6x), BA RMS <= 0.648 px; seeds 1-4: 0.41%, 0.068 deg, 1.9%, 0.123.
TEST(InitialSfm, RecoversPosesUpToSimilarity) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    ScenarioOptions so;
    so.seed = seed;
    const Scenario sc = MakeScenario(so);
    InitializerOptions opt;
    const int N = so.num_frames, l = 0;
    const RelativePoseResult rel =
        EstimateRelativePose(sc.frames[l].features, sc.frames[N - 1].features, opt);
    ASSERT_TRUE(rel.success) << rel.failure_reason;
    const SfmResult sfm = InitialSfm(opt).Solve(Observations(sc), l, rel.T_i_j);
    ASSERT_TRUE(sfm.success) << sfm.failure_reason;
    ASSERT_EQ(static_cast<int>(sfm.T_l_c.size()), N);
    EXPECT_LT(sfm.ba_rms_px, 1.0);  // 0.5 px noise: RMS of the 2-D error ~0.7 px
    EXPECT_GT(sfm.points_l.size(), 100u);
    EXPECT_TRUE(sfm.T_l_c[l].isApprox(Eigen::Isometry3d::Identity(), 1e-12));

    // The SfM frame is camera l and its unit the l -> newest baseline, so the
    // similarity to the truth is fixed: T_l_c_true = T_w_cl^-1 T_w_ck, scale = baseline.
    const Eigen::Isometry3d T_cl_w = sc.T_w_c[l].inverse();
    const double baseline =
        (sc.T_w_c[N - 1].translation() - sc.T_w_c[l].translation()).norm();
    double path = 0.0, max_pos_err = 0.0, max_rot_err = 0.0;
    Eigen::Matrix3Xd est(3, N), truth(3, N);
    for (int k = 0; k < N; ++k) {
      const Eigen::Isometry3d T_true = T_cl_w * sc.T_w_c[k];
      if (k > 0) path += (sc.T_w_c[k].translation() - sc.T_w_c[k - 1].translation()).norm();
      est.col(k) = sfm.T_l_c[k].translation();
      truth.col(k) = T_true.translation();
      max_pos_err =
          std::max(max_pos_err, (baseline * sfm.T_l_c[k].translation() - T_true.translation()).norm());
      max_rot_err = std::max(max_rot_err, RotationErrorDeg(sfm.T_l_c[k].linear(), T_true.linear()));
    }
    EXPECT_LT(max_pos_err / path, 0.01) << "max position error " << max_pos_err << " m";
    EXPECT_LT(max_rot_err, 0.2);
    // A free Sim(3) (Umeyama) alignment of the camera centres finds the same scale.
    const Eigen::Matrix4d S = Eigen::umeyama(est, truth, true);
    const double s = std::cbrt(S.topLeftCorner<3, 3>().determinant());
    EXPECT_NEAR(s, baseline, 0.01 * baseline);
    // Points: error relative to their distance from camera l.
    double max_point_err = 0.0, sum_sq = 0.0;
    for (const auto& [id, p_l] : sfm.points_l) {
      const Eigen::Vector3d p_true = T_cl_w * sc.points_w.at(id);
      const double e = (baseline * p_l - p_true).norm() / p_true.norm();
      max_point_err = std::max(max_point_err, e);
      sum_sq += e * e;
    }
    const double rms_point_err = std::sqrt(sum_sq / sfm.points_l.size());
    std::printf("seed %u: max pose err %.4f m (path %.2f m), max rot err %.3f deg, point rel err "
                "rms %.4f max %.4f, BA RMS %.3f px, %zu points\n",
                seed, max_pos_err, path, max_rot_err, rms_point_err, max_point_err, sfm.ba_rms_px,
                sfm.points_l.size());
    EXPECT_LT(rms_point_err, 0.03);  // depth noise at 10 m over a ~1 m baseline: ~1-2%
    EXPECT_LT(max_point_err, 0.2);
  }
}

// Gross tracking errors on 10 of 150 features (20-40 px jumps in every frame
// after the first): RANSAC, the Huber loss and the post-BA rejection keep the
// poses as accurate as without them, and the corrupted points are dropped.
TEST(InitialSfm, ToleratesOutlierTracks) {
  ScenarioOptions so;
  so.seed = 2;
  Scenario sc = MakeScenario(so);
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> jump(20.0, 40.0), angle(0.0, 2.0 * M_PI);
  std::set<int64_t> corrupted;
  for (int64_t id = 0; id < 10; ++id) {
    corrupted.insert(id);
    for (int k = 1; k < so.num_frames; ++k) {
      auto it = sc.frames[k].features.find(id);
      if (it == sc.frames[k].features.end()) continue;
      const double a = angle(rng), d = jump(rng) / so.focal_px;
      it->second.x() += d * std::cos(a);
      it->second.y() += d * std::sin(a);
    }
  }
  InitializerOptions opt;
  const int N = so.num_frames;
  const RelativePoseResult rel =
      EstimateRelativePose(sc.frames[0].features, sc.frames[N - 1].features, opt);
  ASSERT_TRUE(rel.success) << rel.failure_reason;
  const SfmResult sfm = InitialSfm(opt).Solve(Observations(sc), 0, rel.T_i_j);
  ASSERT_TRUE(sfm.success) << sfm.failure_reason;
  const Eigen::Isometry3d T_c0_w = sc.T_w_c[0].inverse();
  const double baseline = (sc.T_w_c[N - 1].translation() - sc.T_w_c[0].translation()).norm();
  double max_pos_err = 0.0, max_rot_err = 0.0, path = 0.0;
  for (int k = 0; k < N; ++k) {
    const Eigen::Isometry3d T_true = T_c0_w * sc.T_w_c[k];
    if (k > 0) path += (sc.T_w_c[k].translation() - sc.T_w_c[k - 1].translation()).norm();
    max_pos_err = std::max(max_pos_err,
                           (baseline * sfm.T_l_c[k].translation() - T_true.translation()).norm());
    max_rot_err = std::max(max_rot_err, RotationErrorDeg(sfm.T_l_c[k].linear(), T_true.linear()));
  }
  // As accurate as without outliers: the same bound relative to the path as above (it was
  // 0.01 m "on a ~1 m path", but the path is 1.0-1.7 m over seeds). Measured 5.9 mm = 0.56%,
  // 0.058 deg. 30 draws (scenario and jump seeds): <= 0.88% and 0.112 deg, except one at 2.55%
  // (26 mm, 0.18 deg, BA RMS 0.69 px): the rejected points' Huber pull stays in the poses, as
  // the bundle adjustment is not re-solved without them (reported).
  EXPECT_LT(max_pos_err / path, 0.01) << "max position error " << max_pos_err << " m";
  EXPECT_LT(max_rot_err, 0.2);
  int kept_corrupted = 0;
  for (const int64_t id : corrupted) kept_corrupted += static_cast<int>(sfm.points_l.count(id));
  EXPECT_EQ(kept_corrupted, 0);
  EXPECT_LT(sfm.ba_rms_px, 1.0);
  std::printf("outliers: max pos err %.4f m, max rot err %.3f deg, %d points rejected, BA RMS "
              "%.3f px\n",
              max_pos_err, max_rot_err, sfm.num_rejected_points, sfm.ba_rms_px);
}

TEST(InitialSfm, BadReferenceFrameThrows) {
  ScenarioOptions so;
  const Scenario sc = MakeScenario(so);
  const InitialSfm sfm{InitializerOptions{}};
  EXPECT_THROW(sfm.Solve(Observations(sc), so.num_frames - 1, Eigen::Isometry3d::Identity()),
               std::invalid_argument);
  EXPECT_THROW(sfm.Solve(Observations(sc), -1, Eigen::Isometry3d::Identity()),
               std::invalid_argument);
}

TEST(InitializerOptions, ValidateNamesTheField) {
  InitializerOptions opt;
  opt.focal_length_px = -1.0;
  try {
    opt.Validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("focal_length_px"), std::string::npos) << e.what();
  }
  opt = InitializerOptions{};
  opt.min_pnp_points = 2;
  EXPECT_THROW(opt.Validate(), std::invalid_argument);
  EXPECT_NO_THROW(InitializerOptions{}.Validate());
}

}  // namespace
}  // namespace mdevio::backend
