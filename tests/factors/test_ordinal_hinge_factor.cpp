// Tests of the ordinal hinge r_O (paper eq. 6): inactive with margin, value
// and slopes when violated, the documented derivative at the kink, and
// analytic vs numeric vs AutoDiff away from the kink.
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "jacobian_test_utils.h"
#include "mdevio/factors/ordinal_hinge_factor.h"

namespace mdevio {
namespace {

struct Eval {
  bool ok;
  double r, d_r_d_lambda_i, d_r_d_lambda_j;
};

Eval Evaluate(const ceres::CostFunction& f, double lambda_i, double lambda_j) {
  Eval e{};
  double* J[2] = {&e.d_r_d_lambda_i, &e.d_r_d_lambda_j};
  const double* p[2] = {&lambda_i, &lambda_j};
  e.ok = f.Evaluate(p, &e.r, J);
  return e;
}

std::vector<const ceres::CostFunction*> Both(const ceres::CostFunction& a,
                                             const ceres::CostFunction& b) {
  return {&a, &b};
}

TEST(OrdinalHinge, ZeroWhenOrderHoldsWithMargin) {
  OrdinalHingeFactor f;  // w_O = 10, eps_ratio = 0.02
  std::unique_ptr<ceres::CostFunction> ad(OrdinalHingeResidual::Create());
  // lambda_i = 0.5 (2 m), lambda_j = 0.25 (4 m): i is nearer by far more than eps.
  for (const ceres::CostFunction* c : Both(f, *ad)) {
    const Eval e = Evaluate(*c, 0.5, 0.25);
    ASSERT_TRUE(e.ok);
    EXPECT_EQ(e.r, 0.0);
    EXPECT_EQ(e.d_r_d_lambda_i, 0.0);
    EXPECT_EQ(e.d_r_d_lambda_j, 0.0);
  }
  // Order holds but inside the margin (lambda_i - lambda_j < eps): active.
  EXPECT_GT(Evaluate(f, 0.5, 0.495).r, 0.0);
}

TEST(OrdinalHinge, ValueAndSlopeWhenViolated) {
  const OrdinalHingeParams params{10.0, 0.02};
  OrdinalHingeFactor f(params);
  std::unique_ptr<ceres::CostFunction> ad(OrdinalHingeResidual::Create(params));
  const double sw = std::sqrt(10.0);
  // lambda_i = 0.4, lambda_j = 0.5: r = sqrt(10) · (0.5 + 0.008 - 0.4).
  for (const ceres::CostFunction* c : Both(f, *ad)) {
    const Eval e = Evaluate(*c, 0.4, 0.5);
    ASSERT_TRUE(e.ok);
    EXPECT_NEAR(e.r, sw * 0.108, 1e-14);
    EXPECT_NEAR(e.d_r_d_lambda_i, -sw * (1.0 - 0.02), 1e-14);
    EXPECT_NEAR(e.d_r_d_lambda_j, sw, 1e-14);
  }
  // Another weight and margin.
  const OrdinalHingeParams p2{4.0, 0.1};
  const Eval e = Evaluate(OrdinalHingeFactor(p2), 1.0, 1.0);
  EXPECT_NEAR(e.r, 2.0 * 0.1, 1e-14);
  EXPECT_NEAR(e.d_r_d_lambda_i, -2.0 * 0.9, 1e-14);
  EXPECT_NEAR(e.d_r_d_lambda_j, 2.0, 1e-14);
}

// Exactly at the kink, h = lambda_j - (1 - eps_ratio) · lambda_i = 0: the
// documented choice is the inactive branch (zero Jacobians), in both forms;
// one ulp past it, the active slopes.
TEST(OrdinalHinge, KinkUsesInactiveBranch) {
  OrdinalHingeFactor f;
  std::unique_ptr<ceres::CostFunction> ad(OrdinalHingeResidual::Create());
  const double lambda_i = 0.5;
  const double lambda_j = (1.0 - 0.02) * lambda_i;
  for (const ceres::CostFunction* c : Both(f, *ad)) {
    const Eval e = Evaluate(*c, lambda_i, lambda_j);
    ASSERT_TRUE(e.ok);
    EXPECT_EQ(e.r, 0.0);
    EXPECT_EQ(e.d_r_d_lambda_i, 0.0);
    EXPECT_EQ(e.d_r_d_lambda_j, 0.0);
    const Eval past = Evaluate(*c, lambda_i, std::nextafter(lambda_j, 1.0));
    EXPECT_GT(past.r, 0.0);
    EXPECT_LT(past.r, 1e-15);  // continuous through the kink
    EXPECT_NEAR(past.d_r_d_lambda_i, -std::sqrt(10.0) * 0.98, 1e-14);
    EXPECT_NEAR(past.d_r_d_lambda_j, std::sqrt(10.0), 1e-14);
  }
}

// Random points on both sides, kept at least 1e-4 from the kink so the
// central difference (step 1e-7) never straddles it: analytic equals numeric
// (exact for a piecewise-linear function, up to rounding ~1e-16 / 1e-7) and
// AutoDiff (identical branches).
TEST(OrdinalHinge, JacobiansMatchNumericAndAutoDiff) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  OrdinalHingeFactor f;
  std::unique_ptr<ceres::CostFunction> ad(OrdinalHingeResidual::Create());
  int active = 0, checked = 0;
  while (checked < 30) {
    double lambda_i = u(rng), lambda_j = u(rng);
    if (std::abs(lambda_j - 0.98 * lambda_i) < 1e-4) continue;
    ++checked;
    active += (lambda_j - 0.98 * lambda_i) > 0.0;
    EXPECT_TRUE(test::CheckAgainstNumeric(f, {&lambda_i, &lambda_j}, {}, 1e-7, 1e-7));
    EXPECT_TRUE(test::CheckAgainstReference(f, *ad, {&lambda_i, &lambda_j}, {}, 1e-14));
  }
  // Both branches were exercised: measured 12 of 30 active; seeds 1-30: 9-21 (Binomial(30, ~0.5),
  // so [5, 25] is mean +- 3.6 sigma).
  EXPECT_GE(active, 5);
  EXPECT_LE(active, 25);
}

TEST(OrdinalHinge, RejectsInvalidInput) {
  OrdinalHingeFactor f;
  std::unique_ptr<ceres::CostFunction> ad(OrdinalHingeResidual::Create());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const ceres::CostFunction* c : Both(f, *ad)) {
    EXPECT_FALSE(Evaluate(*c, 0.0, 0.3).ok);
    EXPECT_FALSE(Evaluate(*c, 0.3, -0.1).ok);
    EXPECT_FALSE(Evaluate(*c, nan, 0.3).ok);
    EXPECT_FALSE(Evaluate(*c, 0.3, std::numeric_limits<double>::infinity()).ok);
  }
  EXPECT_THROW(OrdinalHingeFactor(OrdinalHingeParams{-1.0, 0.02}), std::invalid_argument);
  EXPECT_THROW(OrdinalHingeFactor(OrdinalHingeParams{10.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(OrdinalHingeResidual(OrdinalHingeParams{10.0, -0.1}), std::invalid_argument);
}

// In a solve, a violated pair is pushed back to the boundary and no further.
TEST(OrdinalHinge, SolvePushesViolatedPairToBoundary) {
  double lambda_i = 0.4, lambda_j = 0.5;
  ceres::Problem problem;
  problem.AddResidualBlock(OrdinalHingeFactor::Create(), nullptr, &lambda_i, &lambda_j);
  problem.SetParameterBlockConstant(&lambda_i);
  ceres::Solver::Options options;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  // Levenberg-Marquardt approaches the boundary from the violated side and
  // stops on its function tolerance (measured 3.6e-10 away).
  EXPECT_NEAR(lambda_j, 0.98 * 0.4, 1e-8);
  EXPECT_GE(lambda_j, 0.98 * 0.4);
}

}  // namespace
}  // namespace mdevio
