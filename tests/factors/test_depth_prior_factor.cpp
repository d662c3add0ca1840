// Tests of the depth-consistency prior r_D (paper eq. 5), both forms, and of
// the variance gate w_gate (paper eq. 2).
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "jacobian_test_utils.h"
#include "mdevio/factors/depth_prior_factor.h"

namespace mdevio {
namespace {

using test::CheckAgainstNumeric;
using test::CheckAgainstReference;

// The residual is linear in every block, so central differences are exact up
// to rounding (~1e-16 · |r| / h ≈ 1e-10 with |r| < 100, h = 1e-6).
constexpr double kNumericTol = 1e-8;
constexpr double kAutoDiffTol = 1e-12;

double Eval(const ceres::CostFunction& f, std::vector<const double*> params) {
  double r = std::nan("");
  EXPECT_TRUE(f.Evaluate(params.data(), &r, nullptr));
  return r;
}

TEST(DepthPrior, ValueConstantAffine) {
  // lambda = 0.5, s · d_mde + t = 2 · 0.15 + 0.1 = 0.4, w_D · w_gate = 180.
  const double lambda = 0.5;
  DepthPriorFactor f(0.15, 2.0, 0.1, 300.0, 0.6);
  EXPECT_NEAR(Eval(f, {&lambda}), std::sqrt(180.0) * 0.1, 1e-12);
  std::unique_ptr<ceres::CostFunction> ad(DepthPriorResidual::Create(0.15, 2.0, 0.1, 300.0, 0.6));
  EXPECT_NEAR(Eval(*ad, {&lambda}), std::sqrt(180.0) * 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(f.sqrt_weight(), std::sqrt(180.0));
  // Default w_gate = 1: the stiffness is sqrt(w_D).
  EXPECT_NEAR(Eval(DepthPriorFactor(0.15, 2.0, 0.1, 100.0), {&lambda}), 10.0 * 0.1, 1e-12);
}

TEST(DepthPrior, ValueAffineBlock) {
  const double lambda = 0.5;
  const double affine[2] = {2.0, 0.1};
  DepthPriorAffineFactor f(0.15, 300.0, 0.6);
  EXPECT_NEAR(Eval(f, {&lambda, affine}), std::sqrt(180.0) * 0.1, 1e-12);
  std::unique_ptr<ceres::CostFunction> ad(DepthPriorAffineResidual::Create(0.15, 300.0, 0.6));
  EXPECT_NEAR(Eval(*ad, {&lambda, affine}), std::sqrt(180.0) * 0.1, 1e-12);
  // Jacobians: d/dlambda = k, d/ds = -k · d_mde, d/dt = -k with k = sqrt(180).
  double r, J0, J1[2];
  double* J[2] = {&J0, J1};
  const double* params[2] = {&lambda, affine};
  ASSERT_TRUE(f.Evaluate(params, &r, J));
  const double k = std::sqrt(180.0);
  EXPECT_NEAR(J0, k, 1e-12);
  EXPECT_NEAR(J1[0], -k * 0.15, 1e-12);
  EXPECT_NEAR(J1[1], -k, 1e-12);
}

// Both forms at 25 random points: analytic vs numeric vs AutoDiff, and the
// affine form equal to the constant form when its block holds the constants.
TEST(DepthPrior, JacobiansAndFormsAgreeAtRandomPoints) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 25; ++k) {
    double lambda = 0.05 + u(rng);  // 1-20 m
    double affine[2] = {0.2 + 3.0 * u(rng), 0.2 * u(rng) - 0.1};
    const double d_mde = u(rng), w_D = 300.0 * u(rng), w_gate = u(rng);
    DepthPriorFactor fc(d_mde, affine[0], affine[1], w_D, w_gate);
    DepthPriorAffineFactor fa(d_mde, w_D, w_gate);
    std::unique_ptr<ceres::CostFunction> adc(
        DepthPriorResidual::Create(d_mde, affine[0], affine[1], w_D, w_gate));
    std::unique_ptr<ceres::CostFunction> ada(DepthPriorAffineResidual::Create(d_mde, w_D, w_gate));
    EXPECT_TRUE(CheckAgainstNumeric(fc, {&lambda}, {}, 1e-6, kNumericTol));
    EXPECT_TRUE(CheckAgainstNumeric(fa, {&lambda, affine}, {}, 1e-6, kNumericTol));
    EXPECT_TRUE(CheckAgainstReference(fc, *adc, {&lambda}, {}, kAutoDiffTol));
    EXPECT_TRUE(CheckAgainstReference(fa, *ada, {&lambda, affine}, {}, kAutoDiffTol));
    const double expected = std::sqrt(w_D * w_gate) * (lambda - (affine[0] * d_mde + affine[1]));
    EXPECT_NEAR(Eval(fc, {&lambda}), expected, 1e-12);
    EXPECT_NEAR(Eval(fa, {&lambda, affine}), expected, 1e-12);
  }
}

TEST(DepthPrior, EvaluateFailsOnInvalidState) {
  DepthPriorFactor fc(0.3, 1.0, 0.0, 100.0);
  DepthPriorAffineFactor fa(0.3, 100.0);
  std::unique_ptr<ceres::CostFunction> adc(DepthPriorResidual::Create(0.3, 1.0, 0.0, 100.0));
  std::unique_ptr<ceres::CostFunction> ada(DepthPriorAffineResidual::Create(0.3, 100.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double r, J0, J1[2];
  double* J[2] = {&J0, J1};
  for (double lambda : {0.0, -0.2, nan, std::numeric_limits<double>::infinity()}) {
    const double affine[2] = {1.0, 0.0};
    const double* p[2] = {&lambda, affine};
    EXPECT_FALSE(fc.Evaluate(p, &r, J)) << lambda;
    EXPECT_FALSE(fa.Evaluate(p, &r, J)) << lambda;
    EXPECT_FALSE(adc->Evaluate(p, &r, J)) << lambda;
    EXPECT_FALSE(ada->Evaluate(p, &r, J)) << lambda;
  }
  const double lambda = 0.2;
  const double bad_affine[2] = {nan, 0.0};
  const double* p[2] = {&lambda, bad_affine};
  EXPECT_FALSE(fa.Evaluate(p, &r, J));
  EXPECT_FALSE(ada->Evaluate(p, &r, J));
}

TEST(DepthPrior, ConstructorRejectsBadWeights) {
  EXPECT_THROW(DepthPriorFactor(0.3, 1.0, 0.0, -1.0), std::invalid_argument);
  EXPECT_THROW(DepthPriorFactor(0.3, 1.0, 0.0, 100.0, 1.5), std::invalid_argument);
  EXPECT_THROW(DepthPriorFactor(0.3, 1.0, 0.0, 100.0, -0.1), std::invalid_argument);
  EXPECT_THROW(DepthPriorFactor(std::nan(""), 1.0, 0.0, 100.0), std::invalid_argument);
  EXPECT_THROW(DepthPriorAffineFactor(0.3, std::nan("")), std::invalid_argument);
  EXPECT_THROW(DepthPriorResidual(0.3, std::nan(""), 0.0, 100.0), std::invalid_argument);
}

TEST(WGate, FormulaAndThreshold) {
  const double thresh = 1e-3;
  EXPECT_DOUBLE_EQ(WGate(0.0, thresh), 1.0);
  EXPECT_NEAR(WGate(1e-4, thresh), std::exp(-1.0), 1e-15);  // gamma = 1e4 by default
  EXPECT_NEAR(WGate(3e-4, thresh), std::exp(-3.0), 1e-15);
  EXPECT_NEAR(WGate(1e-4, thresh, 2e3), std::exp(-0.2), 1e-15);
  // At the threshold the prior is kept ("exceeds" drops it), above it is 0.
  EXPECT_NEAR(WGate(thresh, thresh), std::exp(-10.0), 1e-18);
  EXPECT_EQ(WGate(std::nextafter(thresh, 1.0), thresh), 0.0);
  EXPECT_EQ(WGate(0.5, thresh), 0.0);
  // Monotone decreasing below the threshold.
  double prev = 2.0;
  for (double s2 = 0.0; s2 <= thresh; s2 += thresh / 50.0) {
    const double w = WGate(s2, thresh);
    EXPECT_LT(w, prev);
    EXPECT_GT(w, 0.0);
    prev = w;
  }
  EXPECT_THROW(WGate(-1e-6, thresh), std::invalid_argument);
  EXPECT_THROW(WGate(std::nan(""), thresh), std::invalid_argument);
  EXPECT_THROW(WGate(1e-4, -1.0), std::invalid_argument);
  EXPECT_THROW(WGate(1e-4, thresh, -1.0), std::invalid_argument);
}

// The gate's output is a valid factor weight.
TEST(WGate, FeedsTheFactor) {
  const double lambda = 0.5;
  const double w_gate = WGate(2e-4, 1e-3);
  DepthPriorFactor f(0.2, 2.0, 0.0, 300.0, w_gate);
  EXPECT_NEAR(Eval(f, {&lambda}), std::sqrt(300.0 * std::exp(-2.0)) * 0.1, 1e-12);
}

}  // namespace
}  // namespace mdevio
