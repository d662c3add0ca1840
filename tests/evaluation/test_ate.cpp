// ATE: zero for identical and similarity-transformed copies, the known value with known noise,
// rotation error in degrees, and evo's statistics definitions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "mdevio/evaluation/ate.h"

namespace mdevio {
namespace evaluation {
namespace {

Trajectory Wiggle(int n) {
  Trajectory traj;
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i;
    const Eigen::Vector3d p(3.0 * std::sin(0.3 * t) + 0.2 * t, 2.0 * std::sin(0.6 * t),
                            0.5 * std::sin(0.2 * t) + 0.05 * t);
    const Eigen::Quaterniond q = Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.2 * std::sin(t), Eigen::Vector3d::UnitY());
    traj.push_back(t, p, q);
  }
  return traj;
}

AlignmentOptions With(AlignmentType type) {
  AlignmentOptions o;
  o.type = type;
  return o;
}

Similarity3 KnownSimilarity() {
  Similarity3 S;
  S.scale = 0.4;
  S.R = (Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  S.t = Eigen::Vector3d(-2.0, 5.0, 0.3);
  return S;
}

TEST(Ate, GroundTruthAgainstItselfIsZero) {
  const Trajectory gt = Wiggle(500);
  for (AlignmentType type : {AlignmentType::kNone, AlignmentType::kSE3, AlignmentType::kSim3,
                             AlignmentType::kPosYaw}) {
    const AteResult r = ComputeAte(gt, gt, With(type));
    EXPECT_LT(r.translation_m.rmse, 1e-9) << ToString(type);
    EXPECT_LT(r.translation_m.max, 1e-9) << ToString(type);
    EXPECT_LT(r.rotation_deg.max, 1e-6) << ToString(type);
    EXPECT_EQ(r.translation_m.count, 500u);
  }
}

TEST(Ate, Sim3AlignedSimilarityCopyIsZeroAndRecoversTheTransform) {
  const Trajectory gt = Wiggle(500);
  const Similarity3 S = KnownSimilarity();
  const Trajectory est = Transformed(gt, S);  // est = S(gt), so the alignment must be S^-1
  const AteResult r = ComputeAte(gt, est, With(AlignmentType::kSim3));
  EXPECT_LT(r.translation_m.rmse, 1e-9);
  EXPECT_LT(r.rotation_deg.max, 1e-6);
  EXPECT_NEAR(r.alignment.scale, 1.0 / S.scale, 1e-9);
  EXPECT_NEAR((r.alignment.R - S.R.transpose()).norm(), 0.0, 1e-9);
  EXPECT_NEAR((r.alignment.t + S.R.transpose() * S.t / S.scale).norm(), 0.0, 1e-8);

  // SE(3) cannot absorb the scale: the error stays large.
  EXPECT_GT(ComputeAte(gt, est, With(AlignmentType::kSE3)).translation_m.rmse, 0.5);
}

TEST(Ate, KnownNoiseGivesItsRms) {
  const Trajectory gt = Wiggle(2000);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.05);
  Trajectory noisy = gt;
  std::vector<double> noise_norms;
  for (auto& p : noisy.p_w_b) {
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    p += n;
    noise_norms.push_back(n.norm());
  }
  double sse = 0.0;
  for (double e : noise_norms) sse += e * e;
  const double noise_rms = std::sqrt(sse / noise_norms.size());
  std::vector<double> sorted = noise_norms;
  std::sort(sorted.begin(), sorted.end());

  // Unaligned: the errors are the noise vectors themselves.
  const AteResult plain = ComputeAte(gt, noisy, With(AlignmentType::kNone));
  EXPECT_NEAR(plain.translation_m.rmse, noise_rms, 1e-12);
  EXPECT_NEAR(plain.translation_m.max, sorted.back(), 1e-12);
  EXPECT_NEAR(plain.translation_m.median, 0.5 * (sorted[999] + sorted[1000]), 1e-12);

  // Moved by a known similarity, then Sim(3)-aligned: the optimum can only be below the noise
  // (S^-1 itself achieves exactly noise_rms), and with 7 parameters fitted on 6000 coordinates
  // it absorbs about 7/6000 of the squared noise, so within 1 %.
  const Trajectory est = Transformed(noisy, KnownSimilarity());
  const AteResult aligned = ComputeAte(gt, est, With(AlignmentType::kSim3));
  // rmse^2 / noise_rms^2 ~ 1 - chi2(7) / 6000 (measured rmse ratio 0.9989), so 0.99 (chi2(7) ~ 120)
  // cannot fail by chance; the scale error is ~1e-4.
  std::printf("[measured] Sim(3)-aligned RMSE / noise RMS %.6f, scale error %.1e\n",
              aligned.translation_m.rmse / noise_rms,
              std::abs(aligned.alignment.scale - 1.0 / KnownSimilarity().scale));
  EXPECT_LE(aligned.translation_m.rmse, noise_rms + 1e-12);
  EXPECT_GT(aligned.translation_m.rmse, 0.99 * noise_rms);
  EXPECT_NEAR(aligned.alignment.scale, 1.0 / KnownSimilarity().scale, 1e-2);
}

TEST(Ate, RotationErrorIsTheKnownAngleInDegrees) {
  const Trajectory gt = Wiggle(300);
  Trajectory est = gt;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const double angle_deg = 2.0;
  for (auto& q : est.q_w_b) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis));
  }
  const AteResult r = ComputeAte(gt, est, With(AlignmentType::kNone));
  EXPECT_NEAR(r.rotation_deg.rmse, angle_deg, 1e-9);
  EXPECT_NEAR(r.rotation_deg.min, angle_deg, 1e-9);
  EXPECT_NEAR(r.rotation_deg.max, angle_deg, 1e-9);
  EXPECT_LT(r.translation_m.max, 1e-15);
}

TEST(Ate, PosYawAteIsInvariantToYawAndTranslationOfTheEstimate) {
  const Trajectory gt = Wiggle(500);
  Trajectory noisy = gt;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (auto& p : noisy.p_w_b) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  Similarity3 yaw_shift;
  yaw_shift.R = Eigen::AngleAxisd(1.9, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  yaw_shift.t = Eigen::Vector3d(4.0, -1.0, 2.0);
  const AteResult a = ComputeAte(gt, noisy, With(AlignmentType::kPosYaw));
  const AteResult b = ComputeAte(gt, Transformed(noisy, yaw_shift), With(AlignmentType::kPosYaw));
  EXPECT_NEAR(a.translation_m.rmse, b.translation_m.rmse, 1e-12);
  EXPECT_NEAR(a.rotation_deg.rmse, b.rotation_deg.rmse, 1e-9);
  // ~0.1 sqrt(3) = 0.17 +- 0.003 (500 poses, 4 parameters fitted): 0.1 is > 20 sigma away.
  std::printf("[measured] position+yaw ATE with 0.1 m noise per axis: %.4f m\n", a.translation_m.rmse);
  EXPECT_GT(a.translation_m.rmse, 0.1);  // the noise is still there

  // A roll of the estimate is not removed by position+yaw, but is by SE(3).
  Similarity3 roll;
  roll.R = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Trajectory rolled = Transformed(gt, roll);
  EXPECT_GT(ComputeAte(gt, rolled, With(AlignmentType::kPosYaw)).translation_m.rmse, 0.05);
  EXPECT_LT(ComputeAte(gt, rolled, With(AlignmentType::kSE3)).translation_m.rmse, 1e-9);
}

TEST(Ate, RejectsUnassociatedInput) {
  const Trajectory gt = Wiggle(10);
  EXPECT_THROW(ComputeAte(gt, Wiggle(9), With(AlignmentType::kNone)), std::invalid_argument);
  EXPECT_THROW(ComputeAte(Trajectory(), Trajectory(), With(AlignmentType::kNone)),
               std::invalid_argument);
}

TEST(Statistics, MatchesEvoDefinitions) {
  const ErrorStatistics even = ComputeStatistics({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(even.count, 4u);
  EXPECT_DOUBLE_EQ(even.mean, 2.5);
  EXPECT_DOUBLE_EQ(even.median, 2.5);
  EXPECT_DOUBLE_EQ(even.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(even.std, std::sqrt(1.25));  // population std, numpy's default
  EXPECT_DOUBLE_EQ(even.sse, 30.0);
  EXPECT_DOUBLE_EQ(even.min, 1.0);
  EXPECT_DOUBLE_EQ(even.max, 4.0);
  EXPECT_DOUBLE_EQ(ComputeStatistics({5.0, 1.0, 2.0}).median, 2.0);
  EXPECT_EQ(ComputeStatistics({}).count, 0u);
}

}  // namespace
}  // namespace evaluation
}  // namespace mdevio
