// Alignment: Sim(3), SE(3) and position+yaw recover known transforms; first-N alignment; errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mdevio/evaluation/alignment.h"
#include "mdevio/evaluation/ate.h"

namespace mdevio {
namespace evaluation {
namespace {

// A 3D figure-of-eight with climbing and a varying attitude: no degenerate geometry.
Trajectory Wiggle(int n) {
  Trajectory traj;
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i;
    const Eigen::Vector3d p(3.0 * std::sin(0.3 * t) + 0.2 * t, 2.0 * std::sin(0.6 * t),
                            0.5 * std::sin(0.2 * t) + 0.05 * t);
    const Eigen::Quaterniond q = Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.2 * std::sin(t), Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.1 * std::cos(t), Eigen::Vector3d::UnitX());
    traj.push_back(t, p, q);
  }
  return traj;
}

Similarity3 KnownSimilarity() {
  Similarity3 S;
  S.scale = 2.5;
  S.R = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  S.t = Eigen::Vector3d(10.0, -4.0, 1.5);
  return S;
}

Similarity3 Inverse(const Similarity3& S) {
  Similarity3 inv;
  inv.scale = 1.0 / S.scale;
  inv.R = S.R.transpose();
  inv.t = -(inv.R * S.t) / S.scale;
  return inv;
}

AlignmentOptions With(AlignmentType type, int num_poses = -1) {
  AlignmentOptions o;
  o.type = type;
  o.num_poses = num_poses;
  return o;
}

TEST(Alignment, Sim3RecoversKnownSimilarity) {
  const Trajectory gt = Wiggle(300);
  const Similarity3 S_true = KnownSimilarity();
  // The estimate lives in another frame and scale: gt = S_true(est).
  const Trajectory est = Transformed(gt, Inverse(S_true));
  const Similarity3 S = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kSim3));
  EXPECT_NEAR(S.scale, S_true.scale, 1e-9);
  EXPECT_NEAR((S.R - S_true.R).norm(), 0.0, 1e-9);
  EXPECT_NEAR((S.t - S_true.t).norm(), 0.0, 1e-8);
  EXPECT_NEAR(S.R.determinant(), 1.0, 1e-12);
}

TEST(Alignment, Se3RecoversKnownRigidTransformAndKeepsUnitScale) {
  const Trajectory gt = Wiggle(300);
  Similarity3 S_true = KnownSimilarity();
  S_true.scale = 1.0;
  const Trajectory est = Transformed(gt, Inverse(S_true));
  const Similarity3 S = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kSE3));
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_NEAR((S.R - S_true.R).norm(), 0.0, 1e-9);
  EXPECT_NEAR((S.t - S_true.t).norm(), 0.0, 1e-8);

  // With a scaled estimate SE(3) must not absorb the scale.
  const Trajectory scaled = Transformed(gt, Inverse(KnownSimilarity()));
  EXPECT_EQ(Align(gt.p_w_b, scaled.p_w_b, With(AlignmentType::kSE3)).scale, 1.0);
}

TEST(Alignment, PosYawRecoversKnownYawAndTranslation) {
  const Trajectory gt = Wiggle(300);
  Similarity3 S_true;
  S_true.R = Eigen::AngleAxisd(-2.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  S_true.t = Eigen::Vector3d(-3.0, 7.0, 0.8);
  const Trajectory est = Transformed(gt, Inverse(S_true));
  const Similarity3 S = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kPosYaw));
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_NEAR((S.R - S_true.R).norm(), 0.0, 1e-12);
  EXPECT_NEAR((S.t - S_true.t).norm(), 0.0, 1e-12);
}

TEST(Alignment, PosYawNeverTiltsTheEstimate) {
  // A tilted estimate cannot be fixed by a yaw rotation: the result stays a rotation about z.
  const Trajectory gt = Wiggle(300);
  const Trajectory est = Transformed(gt, Inverse(KnownSimilarity()));
  const Similarity3 S = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kPosYaw));
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_NEAR(S.R(2, 2), 1.0, 1e-15);
  EXPECT_NEAR(S.R(0, 2), 0.0, 1e-15);
  EXPECT_NEAR(S.R(2, 0), 0.0, 1e-15);
}

TEST(Alignment, PosYawIsOptimalOverYaw) {
  // The closed form must be the least-squares minimum over yaw: perturbing its yaw either way
  // raises the squared error (with noise, so the minimum is not zero).
  const Trajectory gt = Wiggle(200);
  Trajectory est = gt;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (auto& p : est.p_w_b) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const Similarity3 S = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kPosYaw));
  auto cost = [&](const Eigen::Matrix3d& R) {
    double c = 0.0;
    Eigen::Vector3d mean_g = Eigen::Vector3d::Zero(), mean_e = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < gt.size(); ++i) {
      mean_g += gt.p_w_b[i] / gt.size();
      mean_e += est.p_w_b[i] / gt.size();
    }
    for (std::size_t i = 0; i < gt.size(); ++i) {
      c += (gt.p_w_b[i] - (R * est.p_w_b[i] + mean_g - R * mean_e)).squaredNorm();
    }
    return c;
  };
  const double c0 = cost(S.R);
  for (double d : {-1e-3, 1e-3}) {
    EXPECT_GT(cost(Eigen::AngleAxisd(d, Eigen::Vector3d::UnitZ()).toRotationMatrix() * S.R), c0);
  }
}

TEST(Alignment, FirstNPosesAlignOnThatPrefixOnly) {
  const Trajectory gt = Wiggle(400);
  const Similarity3 S_true = KnownSimilarity();
  Trajectory est = Transformed(gt, Inverse(S_true));
  // Drift after pose 100: only the first 100 poses agree with S_true.
  for (std::size_t i = 100; i < est.size(); ++i) est.p_w_b[i] += Eigen::Vector3d(0.01, 0.0, 0.0) * (i - 100.0);
  const Similarity3 S_prefix = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kSim3, 100));
  EXPECT_NEAR(S_prefix.scale, S_true.scale, 1e-9);
  EXPECT_NEAR((S_prefix.R - S_true.R).norm(), 0.0, 1e-9);
  EXPECT_NEAR((S_prefix.t - S_true.t).norm(), 0.0, 1e-8);
  const Similarity3 S_all = Align(gt.p_w_b, est.p_w_b, With(AlignmentType::kSim3));
  EXPECT_GT((S_all.t - S_true.t).norm(), 0.1);
}

TEST(Alignment, RejectsMismatchedTooFewAndDegenerateInputs) {
  const Trajectory gt = Wiggle(10);
  std::vector<Eigen::Vector3d> fewer(gt.p_w_b.begin(), gt.p_w_b.begin() + 5);
  EXPECT_THROW(Align(gt.p_w_b, fewer, With(AlignmentType::kSim3)), std::invalid_argument);
  std::vector<Eigen::Vector3d> two(gt.p_w_b.begin(), gt.p_w_b.begin() + 2);
  EXPECT_THROW(Align(two, two, With(AlignmentType::kSE3)), std::invalid_argument);
  EXPECT_NO_THROW(Align(two, two, With(AlignmentType::kPosYaw)));
  const std::vector<Eigen::Vector3d> same(5, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(Align(same, same, With(AlignmentType::kSim3)), std::invalid_argument);
  EXPECT_THROW(Align(same, same, With(AlignmentType::kPosYaw)), std::invalid_argument);
  EXPECT_THROW(ParseAlignmentType("umeyama"), std::invalid_argument);
  EXPECT_EQ(ParseAlignmentType("posyaw"), AlignmentType::kPosYaw);
  // None is the identity whatever the input.
  const Similarity3 I = Align(same, same, With(AlignmentType::kNone));
  EXPECT_EQ(I.scale, 1.0);
  EXPECT_EQ(I.R, Eigen::Matrix3d::Identity());
  EXPECT_EQ(I.t, Eigen::Vector3d::Zero());
}

TEST(Alignment, TransformedRotatesOrientationsButDoesNotScaleThem) {
  const Trajectory gt = Wiggle(20);
  const Similarity3 S = KnownSimilarity();
  const Trajectory moved = Transformed(gt, S);
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_NEAR((moved.p_w_b[i] - (S.scale * S.R * gt.p_w_b[i] + S.t)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((moved.q_w_b[i].toRotationMatrix() - S.R * gt.q_w_b[i].toRotationMatrix()).norm(),
                0.0, 1e-12);
    EXPECT_EQ(moved.t_s[i], gt.t_s[i]);
  }
}

}  // namespace
}  // namespace evaluation
}  // namespace mdevio
