// RPE over distance steps: evo's consecutive pair convention, closed-form errors for scale and
// rotation drift, invariance to a rigid transform of the estimate.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "mdevio/evaluation/alignment.h"
#include "mdevio/evaluation/rpe.h"

namespace mdevio {
namespace evaluation {
namespace {

// Straight line along x with the given spacing, identity orientation.
Trajectory Line(int n, double spacing_m) {
  Trajectory traj;
  for (int i = 0; i < n; ++i) {
    traj.push_back(0.1 * i, Eigen::Vector3d(spacing_m * i, 0, 0), Eigen::Quaterniond::Identity());
  }
  return traj;
}

Trajectory Wiggle(int n) {
  Trajectory traj;
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i;
    const Eigen::Vector3d p(3.0 * std::sin(0.3 * t) + 0.8 * t, 2.0 * std::sin(0.6 * t),
                            0.5 * std::sin(0.2 * t));
    const Eigen::Quaterniond q = Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.2 * std::sin(t), Eigen::Vector3d::UnitY());
    traj.push_back(t, p, q);
  }
  return traj;
}

RpeOptions Delta(double delta_m, bool from_gt = true) {
  RpeOptions o;
  o.delta_m = delta_m;
  o.pairs_from_gt = from_gt;
  return o;
}

TEST(RpePairs, ConsecutivePairsRestartThePathAtEachPick) {
  // 0.3 m steps: 10 m is first reached at index 34 (10.2 m); the sum restarts there (the 0.2 m
  // excess is dropped), so the next picks are 68, 102, 136.
  const auto pairs = PairsByPathDistance(Line(150, 0.3), 10.0);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], std::make_pair(std::size_t{34}, std::size_t{68}));
  EXPECT_EQ(pairs[1], std::make_pair(std::size_t{68}, std::size_t{102}));
  EXPECT_EQ(pairs[2], std::make_pair(std::size_t{102}, std::size_t{136}));
  EXPECT_TRUE(PairsByPathDistance(Line(60, 0.3), 10.0).empty());  // one pick only: no pair
  EXPECT_THROW(PairsByPathDistance(Line(10, 1.0), 0.0), std::invalid_argument);
}

TEST(Rpe, PerfectEstimateHasZeroError) {
  const Trajectory gt = Wiggle(800);
  const RpeResult r = ComputeRpe(gt, gt, Delta(5.0));
  ASSERT_GT(r.pairs.size(), 3u);
  EXPECT_LT(r.translation_m.max, 1e-12);
  EXPECT_LT(r.rotation_deg.max, 1e-6);
}

TEST(Rpe, ScaleErrorGivesTheKnownFractionOfEachStep) {
  // est positions = 1.1 gt positions, same orientations: E = Q_ij^-1 P_ij has translation
  // 0.1 R_i_j^T (p_j - p_i), so the error is 0.1 |p_j - p_i| for every pair.
  const Trajectory gt = Wiggle(800);
  Trajectory est = gt;
  for (auto& p : est.p_w_b) p *= 1.1;
  const RpeResult r = ComputeRpe(gt, est, Delta(5.0));
  ASSERT_GT(r.pairs.size(), 3u);
  for (std::size_t k = 0; k < r.pairs.size(); ++k) {
    const auto [i, j] = r.pairs[k];
    EXPECT_NEAR(r.translation_errors_m[k], 0.1 * (gt.p_w_b[j] - gt.p_w_b[i]).norm(), 1e-12);
    EXPECT_LT(r.rotation_errors_deg[k], 1e-6);
  }
}

TEST(Rpe, YawDriftGivesTheKnownRotationAndTranslationErrors) {
  // gt: straight line, identity attitude. est: same positions, attitude Rz(c i). For a pair
  // (i, j): rotation error c (j - i); translation error |Rz(-c i) d - d| = 2 |d| sin(c i / 2).
  const double c = 0.01;
  const Trajectory gt = Line(150, 0.3);
  Trajectory est = gt;
  for (std::size_t i = 0; i < est.size(); ++i) {
    est.q_w_b[i] = Eigen::AngleAxisd(c * i, Eigen::Vector3d::UnitZ());
  }
  const RpeResult r = ComputeRpe(gt, est, Delta(10.0));
  ASSERT_EQ(r.pairs.size(), 3u);
  for (std::size_t k = 0; k < r.pairs.size(); ++k) {
    const auto [i, j] = r.pairs[k];
    const double d = 0.3 * (j - i);
    EXPECT_NEAR(r.rotation_errors_deg[k], c * (j - i) * 180.0 / M_PI, 1e-9);
    EXPECT_NEAR(r.translation_errors_m[k], 2.0 * d * std::sin(c * i / 2.0), 1e-12);
  }
}

TEST(Rpe, InvariantToRigidTransformOfTheEstimate) {
  const Trajectory gt = Wiggle(800);
  Trajectory noisy = gt;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (auto& p : noisy.p_w_b) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  Similarity3 T;
  T.R = (Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, -2, 0.5).normalized())).toRotationMatrix();
  T.t = Eigen::Vector3d(30.0, -7.0, 2.0);
  for (bool from_gt : {true, false}) {
    const RpeResult a = ComputeRpe(gt, noisy, Delta(5.0, from_gt));
    const RpeResult b = ComputeRpe(gt, Transformed(noisy, T), Delta(5.0, from_gt));
    ASSERT_EQ(a.pairs, b.pairs);
    // Two 0.05 m-per-axis position errors per pair: ~0.05 sqrt(6) = 0.12 m RMS, 4x the bound.
    std::printf("[measured] RPE over 5 m (%s pairs) with 0.05 m noise per axis: %.4f m\n",
                from_gt ? "ground-truth" : "estimate", a.translation_m.rmse);
    EXPECT_GT(a.translation_m.rmse, 0.03);
    EXPECT_NEAR(a.translation_m.rmse, b.translation_m.rmse, 1e-10);
    EXPECT_NEAR(a.rotation_deg.rmse, b.rotation_deg.rmse, 1e-8);
  }
}

TEST(Rpe, PairsFromEstimateFollowTheEstimatePath) {
  // The estimate moves twice as far per pose: on its path 10 m is reached at index 17.
  const Trajectory gt = Line(150, 0.3);
  Trajectory est = gt;
  for (auto& p : est.p_w_b) p *= 2.0;
  const RpeResult r = ComputeRpe(gt, est, Delta(10.0, /*from_gt=*/false));
  ASSERT_GE(r.pairs.size(), 2u);
  EXPECT_EQ(r.pairs[0], std::make_pair(std::size_t{17}, std::size_t{34}));
  // Each estimate step of 10.2 m is 5.1 m of ground truth: error 5.1 m.
  EXPECT_NEAR(r.translation_m.max, 5.1, 1e-9);
  EXPECT_NEAR(r.translation_m.min, 5.1, 1e-9);
}

TEST(Rpe, ShortPathGivesNoPairsAndMismatchThrows) {
  const Trajectory gt = Line(20, 0.3);
  const RpeResult r = ComputeRpe(gt, gt, Delta(10.0));
  EXPECT_TRUE(r.pairs.empty());
  EXPECT_EQ(r.translation_m.count, 0u);
  EXPECT_THROW(ComputeRpe(gt, Line(19, 0.3), Delta(10.0)), std::invalid_argument);
}

}  // namespace
}  // namespace evaluation
}  // namespace mdevio
