// FeatureManager: VINS-Mono keyframe rule, DLT triangulation, depth transfer
// when an anchor leaves the window, reprojection errors for outlier removal.
#include <cmath>
#include <map>
#include <stdexcept>

#include <gtest/gtest.h>

#include "mdevio/backend/feature_manager.h"

namespace mdevio::backend {
namespace {

Eigen::Isometry3d CameraAt(double x, double yaw_rad = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, 0.0, 0.0);
  return T;
}

// Points in front of the cameras (world = camera 0 at the origin, z forward).
std::vector<Eigen::Vector3d> Landmarks() {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 30; ++i)
    p.emplace_back(-1.5 + 0.1 * i, std::sin(i) * 0.8, 4.0 + 0.1 * (i % 7));
  return p;
}

std::map<int64_t, Eigen::Vector3d> Observe(const std::vector<Eigen::Vector3d>& pts,
                                           const Eigen::Isometry3d& T_w_c) {
  std::map<int64_t, Eigen::Vector3d> out;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p_c = T_w_c.inverse() * pts[i];
    out[static_cast<int64_t>(i)] = p_c / p_c.z();
  }
  return out;
}

TEST(FeatureManager, KeyframeRuleFollowsParallaxAndTrackCount) {
  FeatureManagerOptions opt;  // 10 px at 460 px, 20 tracked
  const auto pts = Landmarks();
  // Cameras 0.01 m apart: parallax ~ 460 * 0.01 / 4.3 ~ 1 px -> not a keyframe.
  {
    FeatureManager fm(opt);
    EXPECT_TRUE(fm.AddFrame(0, Observe(pts, CameraAt(0.0))).second_newest_is_keyframe);
    EXPECT_TRUE(fm.AddFrame(1, Observe(pts, CameraAt(0.01))).second_newest_is_keyframe);
    const KeyframeDecision d = fm.AddFrame(2, Observe(pts, CameraAt(0.02)));
    EXPECT_EQ(d.tracked, 30);
    EXPECT_NEAR(d.average_parallax_px, 460.0 * 0.01 / 4.3, 0.2);
    EXPECT_FALSE(d.second_newest_is_keyframe);
  }
  // 0.2 m apart: ~21 px -> keyframe.
  {
    FeatureManager fm(opt);
    fm.AddFrame(0, Observe(pts, CameraAt(0.0)));
    fm.AddFrame(1, Observe(pts, CameraAt(0.2)));
    const KeyframeDecision d = fm.AddFrame(2, Observe(pts, CameraAt(0.4)));
    EXPECT_GT(d.average_parallax_px, 15.0);
    EXPECT_TRUE(d.second_newest_is_keyframe);
  }
  // Small motion but only 10 tracked features (< 20) -> keyframe.
  {
    FeatureManager fm(opt);
    const std::vector<Eigen::Vector3d> few(pts.begin(), pts.begin() + 10);
    fm.AddFrame(0, Observe(few, CameraAt(0.0)));
    fm.AddFrame(1, Observe(few, CameraAt(0.01)));
    const KeyframeDecision d = fm.AddFrame(2, Observe(few, CameraAt(0.02)));
    EXPECT_EQ(d.tracked, 10);
    EXPECT_TRUE(d.second_newest_is_keyframe);
  }
}

TEST(FeatureManager, TriangulatesExactlyAndRejectsTinyBaseline) {
  FeatureManagerOptions opt;
  opt.min_triangulation_angle_deg = 1.0;
  const auto pts = Landmarks();
  CameraPoses poses{{0, CameraAt(0.0)}, {1, CameraAt(0.5, 0.05)}, {2, CameraAt(1.0, -0.05)}};
  FeatureManager fm(opt);
  for (int k = 0; k < 3; ++k) fm.AddFrame(k, Observe(pts, poses.at(k)));
  EXPECT_EQ(fm.Triangulate(poses), 30);
  for (const auto& [id, f] : fm.features()) {
    ASSERT_TRUE(f.has_depth);
    EXPECT_NEAR(1.0 / f.inv_depth[0], pts[id].z(), 1e-9) << "feature " << id;
    EXPECT_NEAR(fm.MeanReprojectionErrorPx(f, poses), 0.0, 1e-6);
  }
  // 1 mm baseline at ~4 m is ~0.015 deg of ray angle: below the 1 deg minimum.
  CameraPoses close{{0, CameraAt(0.0)}, {1, CameraAt(0.001)}};
  FeatureManager fm2(opt);
  fm2.AddFrame(0, Observe(pts, close.at(0)));
  fm2.AddFrame(1, Observe(pts, close.at(1)));
  EXPECT_EQ(fm2.Triangulate(close), 0);
}

TEST(FeatureManager, RemovingTheAnchorMovesDepthToTheNextFrame) {
  FeatureManagerOptions opt;
  const auto pts = Landmarks();
  CameraPoses poses{{0, CameraAt(0.0)}, {1, CameraAt(0.5, 0.1)}, {2, CameraAt(1.0)}};
  FeatureManager fm(opt);
  fm.AddFrame(0, Observe(pts, poses.at(0)));
  fm.AddFrame(1, Observe(pts, poses.at(1)));
  fm.AddFrame(2, Observe(pts, poses.at(2)));
  fm.features().at(0).in_problem = true;
  ASSERT_EQ(fm.Triangulate(poses), 30);
  fm.RemoveFrame(0, poses);
  EXPECT_EQ(fm.frames().size(), 2u);
  for (const auto& [id, f] : fm.features()) {
    EXPECT_EQ(f.anchor_frame(), 1);
    ASSERT_TRUE(f.has_depth);
    EXPECT_FALSE(f.in_problem);  // its block must be re-added with the new anchor
    const double z1 = (poses.at(1).inverse() * pts[id]).z();
    EXPECT_NEAR(1.0 / f.inv_depth[0], z1, 1e-9) << "feature " << id;
  }
  // Removing the new anchor moves every depth on to frame 2, the last observation.
  fm.RemoveFrame(1, poses);
  for (const auto& [id, f] : fm.features()) {
    EXPECT_EQ(f.observations.size(), 1u);
    EXPECT_NEAR(1.0 / f.inv_depth[0], (poses.at(2).inverse() * pts[id]).z(), 1e-9);
  }
  fm.RemoveFrame(2, poses);
  EXPECT_TRUE(fm.features().empty());
}

TEST(FeatureManager, ReprojectionErrorMeasuresAShiftedObservation) {
  FeatureManagerOptions opt;
  const auto pts = Landmarks();
  CameraPoses poses{{0, CameraAt(0.0)}, {1, CameraAt(0.5)}, {2, CameraAt(1.0)}};
  FeatureManager fm(opt);
  fm.AddFrame(0, Observe(pts, poses.at(0)));
  fm.AddFrame(1, Observe(pts, poses.at(1)));
  fm.AddFrame(2, Observe(pts, poses.at(2)));
  fm.Triangulate(poses);
  Feature& f = fm.features().at(5);
  f.inv_depth[0] = 1.0 / pts[5].z();  // exact depth
  f.observations[2].point.x() += 20.0 / 460.0;  // 20 px off in the last frame
  // Mean over the two non-anchor observations: (0 + 20) / 2.
  EXPECT_NEAR(fm.MeanReprojectionErrorPx(f, poses), 10.0, 1e-6);
}

TEST(FeatureManager, RejectsBadInputWithAClearMessage) {
  FeatureManager fm(FeatureManagerOptions{});
  std::map<int64_t, Eigen::Vector3d> bad{{7, Eigen::Vector3d(0.1, 0.2, 2.0)}};
  try {
    fm.AddFrame(0, bad);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("feature 7"), std::string::npos) << e.what();
  }
  const std::map<int64_t, Eigen::Vector3d> none;
  fm.AddFrame(1, none);
  EXPECT_THROW(fm.AddFrame(1, none), std::invalid_argument);  // ids must increase
  // A rejected frame changes nothing: the first (good) feature is not added either.
  std::map<int64_t, NewObservation> obs{{3, NewObservation{Eigen::Vector3d(0.1, 0.2, 1.0), Eigen::Vector2d::Zero()}},
                                        {9, NewObservation{Eigen::Vector3d(0.1, 0.2, 1.0),
                                                           Eigen::Vector2d(NAN, 0.0)}}};
  try {
    fm.AddFrame(2, obs, 0.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("feature 9"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("velocity"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fm.features().empty());
  EXPECT_EQ(fm.frames().size(), 1u);
  EXPECT_THROW(fm.AddFrame(2, std::map<int64_t, NewObservation>{}, INFINITY), std::invalid_argument);
  // Velocity and td_meas are stored with the observation.
  obs.at(9).velocity = Eigen::Vector2d(0.3, -0.1);
  fm.AddFrame(2, obs, 0.004);
  const FeatureObservation* o = fm.features().at(9).Find(2);
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(o->velocity, Eigen::Vector2d(0.3, -0.1));
  EXPECT_EQ(o->td_meas, 0.004);
  FeatureManagerOptions opt;
  opt.keyframe_parallax_px = -1.0;
  try {
    FeatureManager bad_fm(opt);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("keyframe_parallax_px"), std::string::npos);
  }
}

}  // namespace
}  // namespace mdevio::backend
