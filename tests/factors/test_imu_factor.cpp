// ImuFactor: analytic Jacobians against numeric differences on the manifold and
// against AutoDiff of ImuResidual, zero residual on exact motion, a small
// solve, re-propagation seen through the factor, and invalid input.
#include "mdevio/factors/imu_factor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "jacobian_test_utils.h"
#include "mdevio/factors/pose_manifold.h"

namespace mdevio {
namespace {

constexpr int64_t kDt200Hz = 5'000'000;  // ns

Eigen::Vector3d Randn3(std::mt19937& rng) {
  std::normal_distribution<double> nd(0.0, 1.0);
  return Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
}

// Random IMU signal around hover over `n` samples at 200 Hz.
std::vector<ImuSample> RandomSamples(std::mt19937& rng, int n) {
  const Eigen::Vector3d a_mean = Randn3(rng) + Eigen::Vector3d(0, 0, 9.81);
  const Eigen::Vector3d w_mean = 0.5 * Randn3(rng);
  std::vector<ImuSample> s(n);
  for (int k = 0; k < n; ++k) {
    s[k].t_ns = k * kDt200Hz;
    s[k].acc = a_mean + 0.5 * Randn3(rng);
    s[k].gyr = w_mean + 0.2 * Randn3(rng);
  }
  return s;
}

// Block storage in the VINS-Mono layout.
struct Blocks {
  double pose_i[7], sb_i[9], pose_j[7], sb_j[9];
  std::vector<double*> Params() { return {pose_i, sb_i, pose_j, sb_j}; }
};

void Store(const ImuState& s, double* pose, double* sb) {
  Eigen::Map<Eigen::Matrix<double, 7, 1>> x(pose);
  Eigen::Map<Eigen::Matrix<double, 9, 1>> y(sb);
  x << s.p_w_b, s.q_w_b.normalized().coeffs();
  y << s.v_w, s.ba, s.bg;
}

ImuState Load(const double* pose, const double* sb) {
  ImuState s;
  s.p_w_b = Eigen::Map<const Eigen::Vector3d>(pose);
  s.q_w_b = Eigen::Map<const Eigen::Quaterniond>(pose + 3);
  s.v_w = Eigen::Map<const Eigen::Vector3d>(sb);
  s.ba = Eigen::Map<const Eigen::Vector3d>(sb + 3);
  s.bg = Eigen::Map<const Eigen::Vector3d>(sb + 6);
  return s;
}

// A random linearization point: a preintegration over 0.1-0.5 s of random IMU
// data with random linearization biases; state i random, state j its
// prediction perturbed (up to ~0.3 rad, decimetres, and bias steps), with the
// biases of i away from the linearization point so the correction terms act.
struct RandomCase {
  std::shared_ptr<ImuPreintegration> pre;
  Blocks b;
};

RandomCase MakeRandomCase(std::mt19937& rng) {
  std::uniform_int_distribution<int> n_samples(21, 101);
  const ImuNoiseParams params;
  const std::vector<ImuSample> s = RandomSamples(rng, n_samples(rng));
  const Eigen::Vector3d ba_lin = 0.1 * Randn3(rng), bg_lin = 0.01 * Randn3(rng);
  RandomCase c;
  c.pre = std::make_shared<ImuPreintegration>(
      IntegrateImuInterval(s, 0, s.back().t_ns, params, ba_lin, bg_lin));
  ImuState si;
  si.p_w_b = 3.0 * Randn3(rng);
  si.q_w_b = Eigen::Quaterniond::UnitRandom();
  si.v_w = 2.0 * Randn3(rng);
  si.ba = ba_lin + 0.05 * Randn3(rng);
  si.bg = bg_lin + 0.005 * Randn3(rng);
  ImuState sj = c.pre->Predict(si);
  sj.p_w_b += 0.1 * Randn3(rng);
  sj.q_w_b = sj.q_w_b * ExpQ(Eigen::Vector3d(0.15 * Randn3(rng)));
  sj.v_w += 0.1 * Randn3(rng);
  sj.ba += 0.02 * Randn3(rng);
  sj.bg += 0.002 * Randn3(rng);
  Store(si, c.b.pose_i, c.b.sb_i);
  Store(sj, c.b.pose_j, c.b.sb_j);
  return c;
}

TEST(ImuFactor, JacobiansMatchNumericAndAutoDiff) {
  std::mt19937 rng(42);
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr, &pose_manifold,
                                                         nullptr};
  double worst_numeric = 0.0;  // max |analytic - numeric| / max(1, |numeric|max) over blocks
  for (int trial = 0; trial < 25; ++trial) {
    RandomCase c = MakeRandomCase(rng);
    const ImuFactor analytic(c.pre);
    std::unique_ptr<ceres::CostFunction> autodiff(ImuResidual::Create(c.pre));
    {
      Eigen::VectorXd r;
      std::vector<Eigen::MatrixXd> Ja;
      ASSERT_TRUE(test::TangentJacobians(analytic, c.b.Params(), manifolds, &r, &Ja));
      const auto Jn = test::NumericTangentJacobians(analytic, c.b.Params(), manifolds, 1e-6);
      for (size_t k = 0; k < Ja.size(); ++k) {
        worst_numeric = std::max(worst_numeric, (Ja[k] - Jn[k]).cwiseAbs().maxCoeff() /
                                                    std::max(1.0, Jn[k].cwiseAbs().maxCoeff()));
      }
    }
    // Central differences with step 1e-6: truncation ~1e-12 and round-off
    // ~1e-16 |r| / 1e-6 relative to the block scale stay below 1e-8 for these
    // whitened magnitudes (|U| up to ~1e5); measured worst 2.5e-10, so 1e-6
    // has margin yet catches any wrong term (those are O(1) relative).
    EXPECT_TRUE(test::CheckAgainstNumeric(analytic, c.b.Params(), manifolds, 1e-6, 1e-6))
        << "trial " << trial;
    // AutoDiff is exact too: only round-off separates them.
    EXPECT_TRUE(test::CheckAgainstReference(analytic, *autodiff, c.b.Params(), manifolds, 1e-9))
        << "trial " << trial;
  }
  std::printf("[jacobians] worst relative analytic-numeric difference over 25 points: %.3g\n",
              worst_numeric);
}

TEST(ImuFactor, JacobiansWithoutBiasOffset) {
  // At the linearization biases the bias-correction terms vanish (phi = 0):
  // checks the small-angle branches of ExpQ / Jr.
  std::mt19937 rng(43);
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr, &pose_manifold,
                                                         nullptr};
  for (int trial = 0; trial < 5; ++trial) {
    RandomCase c = MakeRandomCase(rng);
    Eigen::Map<Eigen::Vector3d>(c.b.sb_i + 3) = c.pre->ba_lin();
    Eigen::Map<Eigen::Vector3d>(c.b.sb_i + 6) = c.pre->bg_lin();
    const ImuFactor analytic(c.pre);
    std::unique_ptr<ceres::CostFunction> autodiff(ImuResidual::Create(c.pre));
    EXPECT_TRUE(test::CheckAgainstNumeric(analytic, c.b.Params(), manifolds, 1e-6, 1e-6));
    EXPECT_TRUE(test::CheckAgainstReference(analytic, *autodiff, c.b.Params(), manifolds, 1e-9));
  }
}

TEST(ImuFactor, ExactAmbientJacobiansOffTheUnitSphere) {
  // Residuals depend on q/|q| only; the ambient Jacobians must be the true
  // derivatives even for non-unit quaternions, compared without any manifold.
  std::mt19937 rng(44);
  for (int trial = 0; trial < 5; ++trial) {
    RandomCase c = MakeRandomCase(rng);
    for (int k = 3; k < 7; ++k) {
      c.b.pose_i[k] *= 1.3;
      c.b.pose_j[k] *= 0.8;
    }
    const ImuFactor analytic(c.pre);
    std::unique_ptr<ceres::CostFunction> autodiff(ImuResidual::Create(c.pre));
    EXPECT_TRUE(test::CheckAgainstReference(analytic, *autodiff, c.b.Params(), {}, 1e-9));
    EXPECT_TRUE(test::CheckAgainstNumeric(analytic, c.b.Params(), {}, 1e-6, 1e-6));
  }
}

// Constant world acceleration with a constant body rate: midpoint integration
// is exact for it, so the true states must give a zero (whitened) residual.
struct ExactMotion {
  Eigen::Vector3d p0{1.0, -2.0, 0.5}, v0{0.8, -0.3, 0.2}, a_w{0.4, 0.3, -0.6};
  Eigen::Vector3d w_b{0.3, -0.5, 0.7};
  Eigen::Quaterniond q0 = ExpQ(Eigen::Vector3d(0.2, 0.4, -1.0));
  Eigen::Vector3d ba{0.05, -0.08, 0.12}, bg{0.003, 0.002, -0.004};

  ImuState At(double t) const {
    ImuState s;
    s.p_w_b = p0 + v0 * t + 0.5 * a_w * t * t;
    s.q_w_b = q0 * ExpQ(Eigen::Vector3d(w_b * t));
    s.v_w = v0 + a_w * t;
    s.ba = ba;
    s.bg = bg;
    return s;
  }
  std::vector<ImuSample> Samples(const Eigen::Vector3d& g, int n) const {
    std::vector<ImuSample> s(n);
    for (int k = 0; k < n; ++k) {
      const ImuState x = At(0.005 * k);
      s[k] = ImuSample{k * kDt200Hz, x.q_w_b.conjugate() * (a_w - g) + ba, w_b + bg};
    }
    return s;
  }
};

TEST(ImuFactor, ZeroResidualForTrueStates) {
  const ImuNoiseParams params;
  const ExactMotion m;
  const std::vector<ImuSample> s = m.Samples(params.gravity_w, 81);
  // Interval [5 ms, 0.3 s] on sample times (not from sample 0): interpolating the
  // rotating body-frame signal between samples would not be exact.
  const int64_t t0 = kDt200Hz, t1 = 300'000'000;
  auto pre = std::make_shared<ImuPreintegration>(
      IntegrateImuInterval(s, t0, t1, params, m.ba, m.bg));
  Blocks b;
  Store(m.At(0.005), b.pose_i, b.sb_i);
  Store(m.At(0.3), b.pose_j, b.sb_j);
  const ImuFactor f(pre);
  Eigen::Matrix<double, 15, 1> r;
  ASSERT_TRUE(f.Evaluate(b.Params().data(), r.data(), nullptr));
  std::printf("[zero residual] max |whitened r| = %.3g (|U|max = %.3g)\n", r.cwiseAbs().maxCoeff(),
              pre->sqrt_information().cwiseAbs().maxCoeff());
  EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-9);
  // The same for the AutoDiff residual.
  std::unique_ptr<ceres::CostFunction> ad(ImuResidual::Create(pre));
  ASSERT_TRUE(ad->Evaluate(b.Params().data(), r.data(), nullptr));
  EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-9);
  // And it is not trivially zero: moving p_j by 1 mm is many sigmas.
  b.pose_j[0] += 1e-3;
  ASSERT_TRUE(f.Evaluate(b.Params().data(), r.data(), nullptr));
  EXPECT_GT(r.norm(), 1.0);
}

TEST(ImuFactor, SolveRecoversStateJ) {
  // With state i fixed, minimizing the factor alone must give Predict(state_i).
  const ImuNoiseParams params;
  const ExactMotion m;
  auto pre = std::make_shared<ImuPreintegration>(
      IntegrateImuInterval(m.Samples(params.gravity_w, 61), 0, 300'000'000, params,
                           m.ba + Eigen::Vector3d(0.02, 0, 0), m.bg));
  Blocks b;
  const ImuState si = m.At(0.0);
  ImuState sj = pre->Predict(si);
  Store(si, b.pose_i, b.sb_i);
  ImuState start = sj;
  start.p_w_b += Eigen::Vector3d(0.3, -0.2, 0.1);
  start.q_w_b = start.q_w_b * ExpQ(Eigen::Vector3d(0.2, -0.1, 0.3));
  start.v_w += Eigen::Vector3d(-0.2, 0.1, 0.3);
  start.ba += Eigen::Vector3d(0.05, 0.05, -0.05);
  start.bg += Eigen::Vector3d(0.01, -0.01, 0.0);
  Store(start, b.pose_j, b.sb_j);

  ceres::Problem problem;
  problem.AddResidualBlock(ImuFactor::Create(pre), nullptr, b.pose_i, b.sb_i, b.pose_j, b.sb_j);
  problem.SetManifold(b.pose_i, new PoseManifold);
  problem.SetManifold(b.pose_j, new PoseManifold);
  problem.SetParameterBlockConstant(b.pose_i);
  problem.SetParameterBlockConstant(b.sb_i);
  ceres::Solver::Options options;
  options.max_num_iterations = 20;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  const ImuState got = Load(b.pose_j, b.sb_j);
  EXPECT_LT((got.p_w_b - sj.p_w_b).norm(), 1e-9);
  EXPECT_LT(LogQ(Eigen::Quaterniond(got.q_w_b.normalized().conjugate() * sj.q_w_b)).norm(), 1e-9);
  EXPECT_LT((got.v_w - sj.v_w).norm(), 1e-9);
  EXPECT_LT((got.ba - sj.ba).norm(), 1e-9);
  EXPECT_LT((got.bg - sj.bg).norm(), 1e-9);
  EXPECT_LT(summary.final_cost, 1e-12);
}

TEST(ImuFactor, SeesRepropagation) {
  // The factor reads the shared preintegration: after Repropagate it evaluates
  // like a factor built on a fresh integration at the new biases.
  std::mt19937 rng(3);
  RandomCase c = MakeRandomCase(rng);
  const ImuNoiseParams params;
  const std::vector<ImuSample> s = RandomSamples(rng, 41);
  const Eigen::Vector3d ba0 = Eigen::Vector3d::Zero(), bg0 = Eigen::Vector3d::Zero();
  auto pre = std::make_shared<ImuPreintegration>(
      IntegrateImuInterval(s, 0, s.back().t_ns, params, ba0, bg0));
  const ImuFactor f(pre);
  const Eigen::Vector3d ba1(0.3, -0.2, 0.1), bg1(0.03, 0.02, -0.02);
  Eigen::Map<Eigen::Vector3d>(c.b.sb_i + 3) = ba1;
  Eigen::Map<Eigen::Vector3d>(c.b.sb_i + 6) = bg1;
  ASSERT_TRUE(pre->NeedsRepropagation(ba1, bg1));
  Eigen::Matrix<double, 15, 1> r_before, r_after, r_fresh;
  ASSERT_TRUE(f.Evaluate(c.b.Params().data(), r_before.data(), nullptr));
  pre->Repropagate(ba1, bg1);
  ASSERT_TRUE(f.Evaluate(c.b.Params().data(), r_after.data(), nullptr));
  const ImuFactor fresh(std::make_shared<ImuPreintegration>(
      IntegrateImuInterval(s, 0, s.back().t_ns, params, ba1, bg1)));
  ASSERT_TRUE(fresh.Evaluate(c.b.Params().data(), r_fresh.data(), nullptr));
  EXPECT_LT((r_after - r_fresh).cwiseAbs().maxCoeff(), 1e-6 * r_fresh.cwiseAbs().maxCoeff());
  // First-order correction is not exact at these bias steps: the results differ.
  EXPECT_GT((r_before - r_fresh).cwiseAbs().maxCoeff(), 1e-3 * r_fresh.cwiseAbs().maxCoeff());
}

TEST(ImuFactor, InvalidInput) {
  std::mt19937 rng(9);
  RandomCase c = MakeRandomCase(rng);
  const ImuFactor f(c.pre);
  std::unique_ptr<ceres::CostFunction> ad(ImuResidual::Create(c.pre));
  Eigen::Matrix<double, 15, 1> r;
  for (double bad : {0.0, std::numeric_limits<double>::quiet_NaN()}) {
    Blocks b = c.b;
    for (int k = 3; k < 7; ++k) b.pose_j[k] = bad;
    EXPECT_FALSE(f.Evaluate(b.Params().data(), r.data(), nullptr));
    if (bad == 0.0) {
      EXPECT_FALSE(ad->Evaluate(b.Params().data(), r.data(), nullptr));
    }
  }
  // A factor needs a finalized preintegration.
  auto raw = std::make_shared<ImuPreintegration>(ImuNoiseParams(), Eigen::Vector3d(0, 0, 9.81),
                                                 Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero());
  raw->Integrate(0.005, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero());
  EXPECT_THROW(ImuFactor{raw}, std::invalid_argument);
  EXPECT_THROW(ImuResidual{raw}, std::invalid_argument);
  EXPECT_THROW(ImuFactor{nullptr}, std::invalid_argument);
  raw->Finalize();
  EXPECT_NO_THROW(ImuFactor{raw});
}

}  // namespace
}  // namespace mdevio
