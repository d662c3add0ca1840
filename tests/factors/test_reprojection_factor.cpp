// Tests of ReprojectionFactor and ReprojectionTdFactor: analytic Jacobians
// against numeric differences on the manifold and against AutoDiff, exact
// residuals for ground truth and known pixel offsets, failure cases, and small
// Ceres solves that recover an inverse depth, a pose and a time offset.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "jacobian_test_utils.h"
#include "mdevio/factors/pose_manifold.h"
#include "mdevio/factors/reprojection_factor.h"
#include "mdevio/factors/reprojection_td_factor.h"

namespace mdevio {
namespace {

using test::CheckAgainstNumeric;
using test::CheckAgainstReference;

constexpr int kNumPoints = 25;
// Central differences with step 1e-6 on a residual whitened by f / sigma
// (~307): truncation error ~h^2 |r'''| is < 1e-9 and rounding ~1e-16 |r| / h
// ~1e-8 (absolute; Jacobian entries reach ~1.2e3). Measured worst error,
// relative to max(1, |J|max) per block, over 2000 random scenes: 2.0e-8, so
// 1e-6 keeps a 50x margin; a 0.1% error in one block already fails it.
constexpr double kNumericStep = 1e-6;
constexpr double kNumericTol = 1e-6;
// Analytic vs AutoDiff: the same function differentiated exactly twice; they
// differ only by rounding in a different operation order (measured 4.6e-13).
constexpr double kAutoDiffTol = 1e-10;

Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

struct Pose {
  Eigen::Quaterniond q;
  Eigen::Vector3d p;
  Pose operator*(const Pose& o) const { return {q * o.q, q * o.p + p}; }
  Pose Inverse() const { return {q.conjugate(), -(q.conjugate() * p)}; }
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return q * x + p; }
};

void Store(const Pose& T, double* block) {
  std::copy(T.p.data(), T.p.data() + 3, block);
  std::copy(T.q.coeffs().data(), T.q.coeffs().data() + 4, block + 3);
}

// Realistic two-view geometry: random body poses, a non-identity extrinsic,
// a point 1-20 m in front of both cameras within a ~100 deg field of view,
// baseline 0.1-1 m and up to ~0.3 rad relative rotation per axis.
struct Scene {
  double pose_i[7], pose_j[7], T_b_c[7], lambda;
  Eigen::Vector2d pts_i, pts_j;  // exact projections
  Pose Twbi, Twbj, Tbc;
  Eigen::Vector3d p_ci;
};

Scene RandomScene(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene s;
  do {
    s.Tbc.q = RandomRotation(rng);
  } while (Eigen::AngleAxisd(s.Tbc.q).angle() < 0.3);
  s.Tbc.p = 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  s.Twbi = {RandomRotation(rng), 5.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))};
  const Pose Twci = s.Twbi * s.Tbc;
  const double z = 1.0 + 9.5 * (u(rng) + 1.0);
  s.p_ci = Eigen::Vector3d(0.6 * z * u(rng), 0.6 * z * u(rng), z);
  const Eigen::Vector3d p_w = Twci * s.p_ci;
  Eigen::Vector3d p_cj;
  Pose Twcj;
  do {
    Eigen::Vector3d dir(u(rng), u(rng), u(rng));
    const double baseline = 0.1 + 0.45 * (u(rng) + 1.0);
    Twcj.p = Twci.p + baseline * dir.normalized();
    Twcj.q = Twci.q * ExpQ(Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)));
    p_cj = Twcj.Inverse() * p_w;
  } while (!(p_cj.z() > 1.0 && p_cj.z() < 20.0 && std::abs(p_cj.x() / p_cj.z()) < 0.8 &&
             std::abs(p_cj.y() / p_cj.z()) < 0.8));
  s.Twbj = Twcj * s.Tbc.Inverse();
  Store(s.Twbi, s.pose_i);
  Store(s.Twbj, s.pose_j);
  Store(s.Tbc, s.T_b_c);
  s.lambda = 1.0 / s.p_ci.z();
  s.pts_i = s.p_ci.head<2>() / s.p_ci.z();
  s.pts_j = p_cj.head<2>() / p_cj.z();
  return s;
}

Eigen::Vector2d Noisy(const Eigen::Vector2d& pts, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 2.0 / 460.0);  // ~2 px
  return pts + Eigen::Vector2d(n(rng), n(rng));
}

Eigen::Vector2d Residual(const ceres::CostFunction& f, const std::vector<double*>& params) {
  Eigen::Vector2d r;
  EXPECT_TRUE(f.Evaluate(params.data(), r.data(), nullptr));
  return r;
}

// ---------------------------------------------------------------- plain factor

TEST(ReprojectionFactor, AnalyticJacobiansMatchNumericOnManifold) {
  std::mt19937 rng(1);
  PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, &pose_manifold,
                                                         &pose_manifold, nullptr};
  for (int k = 0; k < kNumPoints; ++k) {
    Scene s = RandomScene(rng);
    ReprojectionFactor f(s.pts_i, Noisy(s.pts_j, rng));
    EXPECT_TRUE(CheckAgainstNumeric(f, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda}, manifolds,
                                    kNumericStep, kNumericTol))
        << "point " << k;
  }
}

TEST(ReprojectionFactor, AnalyticMatchesAutoDiff) {
  std::mt19937 rng(1);  // the same points as the numeric test
  PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, &pose_manifold,
                                                         &pose_manifold, nullptr};
  for (int k = 0; k < kNumPoints; ++k) {
    Scene s = RandomScene(rng);
    const Eigen::Vector2d obs_j = Noisy(s.pts_j, rng);
    ReprojectionFactor f(s.pts_i, obs_j);
    std::unique_ptr<ceres::CostFunction> ad(ReprojectionResidual::Create(s.pts_i, obs_j));
    EXPECT_TRUE(CheckAgainstReference(f, *ad, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda},
                                      manifolds, kAutoDiffTol))
        << "point " << k;
  }
}

// The header promises a residual of q / |q| and exact ambient Jacobians, so
// plain Euclidean differences in the 4 quaternion coefficients must match too,
// even off the unit sphere.
TEST(ReprojectionFactor, AmbientJacobiansExactForNonUnitQuaternions) {
  std::mt19937 rng(2);
  for (int k = 0; k < kNumPoints; ++k) {
    Scene s = RandomScene(rng);
    const Eigen::Vector2d obs_j = Noisy(s.pts_j, rng);
    ReprojectionFactor f(s.pts_i, obs_j);
    const Eigen::Vector2d r_unit = Residual(f, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda});
    for (int c = 3; c < 7; ++c) {
      s.pose_i[c] *= 1.3;
      s.pose_j[c] *= 0.8;
      s.T_b_c[c] *= 1.1;
    }
    const std::vector<double*> params = {s.pose_i, s.pose_j, s.T_b_c, &s.lambda};
    EXPECT_LT((Residual(f, params) - r_unit).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_TRUE(CheckAgainstNumeric(f, params, {}, kNumericStep, kNumericTol)) << "point " << k;
  }
}

TEST(ReprojectionFactor, ZeroResidualAtGroundTruth) {
  std::mt19937 rng(3);
  for (int k = 0; k < kNumPoints; ++k) {
    Scene s = RandomScene(rng);
    ReprojectionFactor f(s.pts_i, s.pts_j);
    const Eigen::Vector2d r = Residual(f, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda});
    EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-9) << "point " << k << ": " << r.transpose();
  }
}

TEST(ReprojectionFactor, KnownPixelOffsetGivesOffsetOverSigma) {
  std::mt19937 rng(4);
  ReprojectionParams params;  // f = 460 px, sigma = 1.5 px
  const Eigen::Vector2d offset_px(3.0, -2.0);
  for (int k = 0; k < kNumPoints; ++k) {
    Scene s = RandomScene(rng);
    // The observation sits offset_px away from the true projection, so the
    // residual (prediction - observation) is -offset_px / sigma.
    ReprojectionFactor f(s.pts_i, s.pts_j + offset_px / params.focal_length_px, params);
    const Eigen::Vector2d r = Residual(f, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda});
    EXPECT_LT((r + offset_px / params.pixel_sigma_px).cwiseAbs().maxCoeff(), 1e-9)
        << r.transpose();
  }
  // VINS-Mono's weighting (f / 1.5 with f = 460) is the default.
  EXPECT_DOUBLE_EQ(ReprojectionFactor(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()).sqrt_info(),
                   460.0 / 1.5);
}

TEST(ReprojectionFactor, EvaluateFailsOnInvalidState) {
  std::mt19937 rng(5);
  Scene s = RandomScene(rng);
  ReprojectionFactor f(s.pts_i, s.pts_j);
  std::unique_ptr<ceres::CostFunction> ad(ReprojectionResidual::Create(s.pts_i, s.pts_j));
  double r[2];
  double J0[14], J1[14], J2[14], J3[2];
  double* J[4] = {J0, J1, J2, J3};
  auto evaluates = [&](double* pose_i, double* pose_j, double* T_b_c, double lambda) {
    const double* params[4] = {pose_i, pose_j, T_b_c, &lambda};
    const bool a = f.Evaluate(params, r, nullptr);
    const bool b = f.Evaluate(params, r, J);
    const bool c = ad->Evaluate(params, r, nullptr);
    const bool d = ad->Evaluate(params, r, J);
    EXPECT_TRUE(a == b && b == c && c == d) << a << b << c << d;
    return a;
  };
  ASSERT_TRUE(evaluates(s.pose_i, s.pose_j, s.T_b_c, s.lambda));

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(evaluates(s.pose_i, s.pose_j, s.T_b_c, 0.0));
  EXPECT_FALSE(evaluates(s.pose_i, s.pose_j, s.T_b_c, -0.1));
  EXPECT_FALSE(evaluates(s.pose_i, s.pose_j, s.T_b_c, nan));
  EXPECT_FALSE(evaluates(s.pose_i, s.pose_j, s.T_b_c, inf));

  // Camera j turned around its own center (180 deg about its y axis): the
  // point is now behind it.
  Pose Twcj = s.Twbj * s.Tbc;
  Twcj.q = Twcj.q * Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
  double pose_j_behind[7];
  Store(Twcj * s.Tbc.Inverse(), pose_j_behind);
  EXPECT_FALSE(evaluates(s.pose_i, pose_j_behind, s.T_b_c, s.lambda));

  double pose_nan[7];
  std::copy(s.pose_i, s.pose_i + 7, pose_nan);
  pose_nan[1] = nan;
  EXPECT_FALSE(evaluates(pose_nan, s.pose_j, s.T_b_c, s.lambda));
  std::copy(s.pose_i, s.pose_i + 7, pose_nan);
  pose_nan[5] = nan;  // quaternion coefficient
  EXPECT_FALSE(evaluates(pose_nan, s.pose_j, s.T_b_c, s.lambda));
  double zero_q[7] = {0, 0, 0, 0, 0, 0, 0};
  EXPECT_FALSE(evaluates(s.pose_i, s.pose_j, zero_q, s.lambda));
}

TEST(ReprojectionFactor, ConstructorRejectsBadInput) {
  const Eigen::Vector2d ok(0.1, 0.2);
  ReprojectionParams bad_f;
  bad_f.focal_length_px = 0.0;
  ReprojectionParams bad_sigma;
  bad_sigma.pixel_sigma_px = -1.0;
  EXPECT_THROW(ReprojectionFactor(ok, ok, bad_f), std::invalid_argument);
  EXPECT_THROW(ReprojectionFactor(ok, ok, bad_sigma), std::invalid_argument);
  EXPECT_THROW(ReprojectionFactor(Eigen::Vector2d(std::nan(""), 0.0), ok),
               std::invalid_argument);
  EXPECT_THROW(ReprojectionResidual(ok, ok, bad_f), std::invalid_argument);
}

// Drop-in use: a pose block on mdevio::PoseManifold recovered from 30
// features with known depth, from a start 0.1 m / 0.1 rad off.
TEST(ReprojectionFactor, SolveRecoversPoseOnManifold) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene base = RandomScene(rng);
  const Pose Twci = base.Twbi * base.Tbc;
  const Pose Twcj = base.Twbj * base.Tbc;
  ceres::Problem problem;
  std::vector<double> lambdas(30);
  double pose_j[7];
  std::copy(base.pose_j, base.pose_j + 7, pose_j);
  pose_j[0] += 0.1;
  Eigen::Map<Eigen::Quaterniond> q_j(pose_j + 3);
  q_j = q_j * ExpQ(Eigen::Vector3d(0.1, -0.05, 0.05));
  for (int k = 0; k < 30; ++k) {
    const double z = 2.0 + 4.0 * (u(rng) + 1.0);
    const Eigen::Vector3d p_ci(0.4 * z * u(rng), 0.4 * z * u(rng), z);
    const Eigen::Vector3d p_cj = Twcj.Inverse() * (Twci * p_ci);
    ASSERT_GT(p_cj.z(), 0.5);
    lambdas[k] = 1.0 / z;
    problem.AddResidualBlock(
        ReprojectionFactor::Create(p_ci.head<2>() / z, p_cj.head<2>() / p_cj.z()), nullptr,
        base.pose_i, pose_j, base.T_b_c, &lambdas[k]);
    problem.SetParameterBlockConstant(&lambdas[k]);
  }
  problem.SetManifold(base.pose_i, new PoseManifold);
  problem.SetManifold(pose_j, new PoseManifold);
  problem.SetManifold(base.T_b_c, new PoseManifold);
  problem.SetParameterBlockConstant(base.pose_i);
  problem.SetParameterBlockConstant(base.T_b_c);
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(pose_j[c], base.pose_j[c], 1e-8);
  const Eigen::Quaterniond q_true(base.pose_j + 3);
  EXPECT_LT(q_true.angularDistance(Eigen::Quaterniond(pose_j + 3)), 1e-8);
}

// ----------------------------------------------------------- time-offset factor

struct TdCase {
  Scene s;
  TimedObservation obs_i, obs_j;
  double td;
};

TdCase RandomTdCase(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TdCase c;
  c.s = RandomScene(rng);
  c.obs_i = {Noisy(c.s.pts_i, rng), 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.01 * u(rng)};
  c.obs_j = {Noisy(c.s.pts_j, rng), 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.01 * u(rng)};
  c.td = 0.02 * u(rng);
  return c;
}

TEST(ReprojectionTdFactor, AnalyticJacobiansMatchNumericOnManifold) {
  std::mt19937 rng(11);
  PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, &pose_manifold,
                                                         &pose_manifold, nullptr, nullptr};
  for (int k = 0; k < kNumPoints; ++k) {
    TdCase c = RandomTdCase(rng);
    ReprojectionTdFactor f(c.obs_i, c.obs_j);
    EXPECT_TRUE(CheckAgainstNumeric(f, {c.s.pose_i, c.s.pose_j, c.s.T_b_c, &c.s.lambda, &c.td},
                                    manifolds, kNumericStep, kNumericTol))
        << "point " << k;
  }
}

TEST(ReprojectionTdFactor, AnalyticMatchesAutoDiff) {
  std::mt19937 rng(11);
  PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, &pose_manifold,
                                                         &pose_manifold, nullptr, nullptr};
  for (int k = 0; k < kNumPoints; ++k) {
    TdCase c = RandomTdCase(rng);
    ReprojectionTdFactor f(c.obs_i, c.obs_j);
    std::unique_ptr<ceres::CostFunction> ad(ReprojectionTdResidual::Create(c.obs_i, c.obs_j));
    EXPECT_TRUE(CheckAgainstReference(f, *ad,
                                      {c.s.pose_i, c.s.pose_j, c.s.T_b_c, &c.s.lambda, &c.td},
                                      manifolds, kAutoDiffTol))
        << "point " << k;
  }
}

TEST(ReprojectionTdFactor, EqualsPlainFactorWhenTdEqualsTdMeas) {
  std::mt19937 rng(12);
  for (int k = 0; k < kNumPoints; ++k) {
    TdCase c = RandomTdCase(rng);
    c.obs_i.td_meas = c.obs_j.td_meas = c.td;
    ReprojectionTdFactor f_td(c.obs_i, c.obs_j);
    ReprojectionFactor f(c.obs_i.pts, c.obs_j.pts);
    const double* p_td[5] = {c.s.pose_i, c.s.pose_j, c.s.T_b_c, &c.s.lambda, &c.td};
    double r_td[2], r[2], J_td[5][14], J[4][14];
    double* Jp_td[5] = {J_td[0], J_td[1], J_td[2], J_td[3], J_td[4]};
    double* Jp[4] = {J[0], J[1], J[2], J[3]};
    ASSERT_TRUE(f_td.Evaluate(p_td, r_td, Jp_td));
    ASSERT_TRUE(f.Evaluate(p_td, r, Jp));
    for (int a = 0; a < 2; ++a) EXPECT_EQ(r_td[a], r[a]);
    const int sizes[4] = {7, 7, 7, 1};
    for (int b = 0; b < 4; ++b)
      for (int e = 0; e < 2 * sizes[b]; ++e) EXPECT_EQ(J_td[b][e], J[b][e]) << b << " " << e;
  }
}

// Features moving across the image at known velocities, observed with a wrong
// offset estimate td_meas: at the true td the correction puts them back where
// the poses predict, exactly (the image motion is linear here).
TEST(ReprojectionTdFactor, ZeroResidualAtTrueTd) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double td_true = 0.013;
  for (int k = 0; k < kNumPoints; ++k) {
    Scene s = RandomScene(rng);
    TimedObservation oi{{}, 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.004 * u(rng)};
    TimedObservation oj{{}, 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.004 * u(rng)};
    oi.pts = s.pts_i + (td_true - oi.td_meas) * oi.vel;
    oj.pts = s.pts_j + (td_true - oj.td_meas) * oj.vel;
    ReprojectionTdFactor f(oi, oj);
    double td = td_true;
    EXPECT_LT(Residual(f, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda, &td}).cwiseAbs().maxCoeff(),
              1e-9);
    // 5 ms off moves the j-side target by 5 ms · vel_j alone (i-side adds
    // more); the residual must see it.
    td = td_true + 0.005;
    EXPECT_GT(Residual(f, {s.pose_i, s.pose_j, s.T_b_c, &s.lambda, &td}).norm(), 1e-3);
  }
}

// The time offset as a free block: recovered from 20 moving features.
TEST(ReprojectionTdFactor, SolveRecoversTimeOffset) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double td_true = -0.021;
  double td = 0.0;
  ceres::Problem problem;
  std::vector<Scene> scenes(20);
  for (Scene& s : scenes) {
    s = RandomScene(rng);
    TimedObservation oi{{}, 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.0};
    TimedObservation oj{{}, 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.0};
    oi.pts = s.pts_i + (td_true - oi.td_meas) * oi.vel;
    oj.pts = s.pts_j + (td_true - oj.td_meas) * oj.vel;
    problem.AddResidualBlock(ReprojectionTdFactor::Create(oi, oj), nullptr, s.pose_i, s.pose_j,
                             s.T_b_c, &s.lambda, &td);
    problem.SetParameterBlockConstant(s.pose_i);
    problem.SetParameterBlockConstant(s.pose_j);
    problem.SetParameterBlockConstant(s.T_b_c);
    problem.SetParameterBlockConstant(&s.lambda);
  }
  ceres::Solver::Options options;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  EXPECT_NEAR(td, td_true, 1e-10);
}

TEST(ReprojectionTdFactor, EvaluateFailsOnInvalidState) {
  std::mt19937 rng(15);
  TdCase c = RandomTdCase(rng);
  ReprojectionTdFactor f(c.obs_i, c.obs_j);
  double r[2];
  double lambda = c.s.lambda;
  double td = c.td;
  const double* params[5] = {c.s.pose_i, c.s.pose_j, c.s.T_b_c, &lambda, &td};
  EXPECT_TRUE(f.Evaluate(params, r, nullptr));
  lambda = -1.0;
  EXPECT_FALSE(f.Evaluate(params, r, nullptr));
  lambda = c.s.lambda;
  td = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(f.Evaluate(params, r, nullptr));
  TimedObservation bad = c.obs_i;
  bad.vel.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ReprojectionTdFactor(bad, c.obs_j), std::invalid_argument);
}

}  // namespace
}  // namespace mdevio
