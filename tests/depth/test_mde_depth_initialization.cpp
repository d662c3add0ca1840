// MDI's acceptance test (paper eq. 3) against hand-computed geometry.
#include <cmath>

#include <gtest/gtest.h>

#include "mdevio/depth/mde_depth_initialization.h"

namespace mdevio::depth {
namespace {

TEST(MdeDepthInitialization, ReprojectionErrorIsZeroAtTheTrueDepthAndGrowsAway) {
  // Camera j is 0.2 m to the right of the anchor (x), same orientation; the point is at
  // (0.5, 0.1, 4) in the anchor.
  Eigen::Isometry3d T_cj_ca = Eigen::Isometry3d::Identity();
  T_cj_ca.translation() = Eigen::Vector3d(-0.2, 0, 0);
  const Eigen::Vector3d X(0.5, 0.1, 4.0);
  const Eigen::Vector3d p_a = X / X.z();
  const Eigen::Vector3d Xj = T_cj_ca * X;
  const Eigen::Vector3d p_j = Xj / Xj.z();
  const double f = 460.0;
  EXPECT_NEAR(MdiReprojectionErrorPx(p_a, 0.25, T_cj_ca, p_j, f, 0.1), 0.0, 1e-9);
  // At depth 2 m instead of 4: x shifts by 0.2/2 - 0.2/4 = 0.05 normalized = 23 px.
  EXPECT_NEAR(MdiReprojectionErrorPx(p_a, 0.5, T_cj_ca, p_j, f, 0.1), 0.05 * f, 1e-6);
}

TEST(MdeDepthInitialization, RejectsPointsBehindTheOtherCameraAndBadLambda) {
  Eigen::Isometry3d T_cj_ca = Eigen::Isometry3d::Identity();
  T_cj_ca.translation() = Eigen::Vector3d(0, 0, -3.0);  // camera j 3 m ahead of the anchor
  const Eigen::Vector3d p(0, 0, 1);
  EXPECT_TRUE(std::isinf(MdiReprojectionErrorPx(p, 0.5, T_cj_ca, p, 460, 0.1)));  // 2 m: behind
  EXPECT_TRUE(std::isfinite(MdiReprojectionErrorPx(p, 0.2, T_cj_ca, p, 460, 0.1)));  // 5 m
  EXPECT_TRUE(std::isinf(MdiReprojectionErrorPx(p, 0.0, T_cj_ca, p, 460, 0.1)));
  EXPECT_TRUE(std::isinf(MdiReprojectionErrorPx(p, std::nan(""), T_cj_ca, p, 460, 0.1)));
}

}  // namespace
}  // namespace mdevio::depth
