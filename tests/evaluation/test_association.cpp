// Timestamp association: tolerance, offsets, missing poses, one-to-one, coverage.
#include <gtest/gtest.h>

#include <set>

#include "mdevio/evaluation/association.h"

namespace mdevio {
namespace evaluation {
namespace {

// n poses at rate_hz starting at t0; position encodes the index so matches can be checked.
Trajectory Uniform(double t0, double rate_hz, int n) {
  Trajectory traj;
  for (int i = 0; i < n; ++i) {
    traj.push_back(t0 + i / rate_hz, Eigen::Vector3d(i, 0, 0), Eigen::Quaterniond::Identity());
  }
  return traj;
}

TEST(Association, IdenticalStampsMatchOneToOneWithFullCoverage) {
  const Trajectory gt = Uniform(100.0, 20.0, 101);
  const Association a = Associate(gt, gt);
  ASSERT_EQ(a.gt_est_indices.size(), 101u);
  for (std::size_t k = 0; k < a.gt_est_indices.size(); ++k) {
    EXPECT_EQ(a.gt_est_indices[k].first, k);
    EXPECT_EQ(a.gt_est_indices[k].second, k);
  }
  EXPECT_NEAR(a.coverage, 1.0, 1e-12);
}

TEST(Association, OffsetWithinToleranceMatchesNearestBeyondDoesNot) {
  // gt at 200 Hz (5 ms), estimate at 20 Hz offset by 2 ms: every estimate pose has its gt pose
  // 2 ms away and the next one 3 ms away.
  const Trajectory gt = Uniform(0.0, 200.0, 2001);
  const Trajectory est = Uniform(0.002, 20.0, 200);
  const Association a = Associate(gt, est);
  ASSERT_EQ(a.gt_est_indices.size(), 200u);
  for (std::size_t k = 0; k < 200; ++k) {
    EXPECT_EQ(a.gt_est_indices[k].first, 10 * k);
    EXPECT_EQ(a.gt_est_indices[k].second, k);
  }
  // Covered: from gt pose 0 to gt pose 1990 of 0..2000.
  EXPECT_NEAR(a.coverage, 1990.0 / 2000.0, 1e-12);

  // An offset larger than the tolerance leaves nothing, unless it is compensated.
  const Trajectory late = Uniform(0.5, 10.0, 50);  // on the 200 Hz grid, 0.5 s late
  const Trajectory gt_coarse = Uniform(0.0, 10.0, 60);
  EXPECT_EQ(Associate(gt_coarse, Uniform(0.02, 10.0, 50)).gt_est_indices.size(), 0u);
  AssociationOptions shifted;
  shifted.est_time_offset_s = -0.02;
  EXPECT_EQ(Associate(gt_coarse, Uniform(0.02, 10.0, 50), shifted).gt_est_indices.size(), 50u);
  AssociationOptions loose;
  loose.max_time_diff_s = 0.03;
  EXPECT_EQ(Associate(gt_coarse, Uniform(0.02, 10.0, 50), loose).gt_est_indices.size(), 50u);
  EXPECT_EQ(Associate(gt_coarse, late).gt_est_indices.front().first, 5u);
}

TEST(Association, MissingEstimatePosesReduceCoverage) {
  // 60 s of gt at 100 Hz; estimate at 10 Hz but lost between 20 s and 35 s.
  const Trajectory gt = Uniform(0.0, 100.0, 6001);
  Trajectory est;
  for (int i = 0; i <= 600; ++i) {
    const double t = 0.1 * i;
    if (t > 20.0 + 1e-9 && t < 35.0 - 1e-9) continue;
    est.push_back(t + 0.003, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  }
  const Association a = Associate(gt, est);
  EXPECT_EQ(a.gt_est_indices.size(), est.size());
  // Covered [0, 20] and [35, 60]: 45 of 60 s.
  EXPECT_NEAR(a.coverage, 45.0 / 60.0, 1e-9);

  // An estimate that starts late and ends early covers only its span.
  const Trajectory part = Uniform(10.0, 10.0, 201);  // 10 s .. 30 s
  EXPECT_NEAR(Associate(gt, part).coverage, 20.0 / 60.0, 1e-9);
}

TEST(Association, IsOneToOneWhenEstimateIsDenser) {
  // Estimate at 1 kHz against gt at 10 Hz: each gt pose must get exactly one estimate pose, the
  // closest one in time.
  const Trajectory gt = Uniform(0.0, 10.0, 11);
  const Trajectory est = Uniform(0.0004, 1000.0, 1000);
  const Association a = Associate(gt, est);
  ASSERT_EQ(a.gt_est_indices.size(), 11u);  // the last estimate (0.9994 s) takes gt pose 1.0 s
  std::set<std::size_t> used_est;
  for (const auto& [g, e] : a.gt_est_indices) {
    EXPECT_TRUE(used_est.insert(e).second) << "estimate pose " << e << " used twice";
    EXPECT_NEAR(est.t_s[e], gt.t_s[g], 0.0006 + 1e-12);
  }
  EXPECT_EQ(a.gt_est_indices[3].second, 300u);  // 0.3004 is closer to 0.3 than 0.2994
}

TEST(Association, SelectAssociatedPairsTheRightPoses) {
  const Trajectory gt = Uniform(0.0, 200.0, 400);
  const Trajectory est = Uniform(0.001, 20.0, 40);
  const AssociatedTrajectories m = SelectAssociated(gt, est, Associate(gt, est));
  ASSERT_EQ(m.gt.size(), 40u);
  ASSERT_EQ(m.est.size(), 40u);
  for (std::size_t k = 0; k < 40; ++k) {
    EXPECT_EQ(m.gt.p_w_b[k].x(), 10.0 * k);
    EXPECT_EQ(m.est.p_w_b[k].x(), static_cast<double>(k));
    EXPECT_NEAR(m.est.t_s[k] - m.gt.t_s[k], 0.001, 1e-12);
  }
}

TEST(Association, EmptyInputsGiveNothing) {
  const Trajectory gt = Uniform(0.0, 10.0, 10);
  EXPECT_TRUE(Associate(gt, Trajectory()).gt_est_indices.empty());
  EXPECT_EQ(Associate(gt, Trajectory()).coverage, 0.0);
  EXPECT_TRUE(Associate(Trajectory(), gt).gt_est_indices.empty());
  AssociationOptions bad;
  bad.max_time_diff_s = -1.0;
  EXPECT_THROW(Associate(gt, gt, bad), std::invalid_argument);
}

}  // namespace
}  // namespace evaluation
}  // namespace mdevio
