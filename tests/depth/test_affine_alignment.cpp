// Affine alignment (paper 3.5): RANSAC with s > 0, least squares on the inliers, EMA.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mdevio/depth/affine_alignment.h"
#include "mdevio/depth/variance_gate.h"

namespace mdevio::depth {
namespace {

// n correspondences of lambda = s d + t plus noise on lambda (a triangulated inverse depth has
// about the same absolute error at any depth); exactly outlier_fraction of them (evenly spread)
// are gross outliers, lambda drawn independently of d.
std::vector<DepthCorrespondence> Make(int n, double s, double t, double outlier_fraction,
                                      double noise_sigma, uint32_t seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> lam(0.1, 2.0);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  std::vector<DepthCorrespondence> c;
  for (int i = 0; i < n; ++i) {
    const double lambda = lam(g);
    DepthCorrespondence x;
    x.lambda = lambda;
    x.d = (lambda - t) / s;
    x.lambda = std::max(1e-3, lambda + noise(g));
    if (std::floor((i + 1) * outlier_fraction) > std::floor(i * outlier_fraction))
      x.lambda = lam(g) * 3.0 + 0.5;  // far off the line
    c.push_back(x);
  }
  return c;
}

TEST(AffineAlignment, RecoversKnownScaleAndShiftWith30PercentOutliers) {
  AffineAlignmentOptions o;
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const auto c = Make(100, 0.37, 0.05, 0.30, 0.01, seed);  // sigma 0.01 1/m
    const AffineFit fit = FitAffine(c, o, &rng);
    ASSERT_TRUE(fit.ok) << fit.refused;
    // 0.01 1/m of noise on 70 inliers: s and t within 2 % / 0.01 (seeds 1-10).
    EXPECT_NEAR(fit.s, 0.37, 0.02 * 0.37) << "seed " << seed;
    EXPECT_NEAR(fit.t, 0.05, 0.01) << "seed " << seed;
    // The 70 true inliers less the nearest-to-zero lambdas whose noise leaves the relative band
    // (15 % of 0.1 is 1.5 sigma), plus the few outliers that land inside it by chance.
    EXPECT_GE(fit.num_inliers, 65);
    EXPECT_LE(fit.num_inliers, 76);
  }
}

TEST(AffineAlignment, ExactDataGivesTheExactFit) {
  std::vector<DepthCorrespondence> c;
  for (int i = 0; i < 20; ++i) c.push_back({0.1 * i + 0.2, 2.5 * (0.1 * i + 0.2) - 0.1});
  const AffineFit ls = FitAffineLeastSquares(c);
  ASSERT_TRUE(ls.ok);
  EXPECT_NEAR(ls.s, 2.5, 1e-12);
  EXPECT_NEAR(ls.t, -0.1, 1e-12);
}

TEST(AffineAlignment, RefusesTooFewCorrespondences) {
  AffineAlignmentOptions o;
  std::mt19937_64 rng(1);
  const auto c = Make(o.min_correspondences - 1, 1.0, 0.0, 0.0, 0.0, 3);
  const AffineFit fit = FitAffine(c, o, &rng);
  EXPECT_FALSE(fit.ok);
  EXPECT_NE(fit.refused.find("too few correspondences"), std::string::npos) << fit.refused;
}

TEST(AffineAlignment, RefusesANegativeScale) {
  // Network order reversed against the geometry: no s > 0 explains the data.
  AffineAlignmentOptions o;
  std::mt19937_64 rng(1);
  std::vector<DepthCorrespondence> c;
  for (int i = 0; i < 40; ++i) c.push_back({1.0 - 0.02 * i, 0.1 + 0.02 * i});
  // The rank-correlation test sees the reversed order first (rho = -1) ...
  AffineFit fit = FitAffine(c, o, &rng);
  EXPECT_FALSE(fit.ok);
  EXPECT_NE(fit.refused.find("rank correlation -1"), std::string::npos) << fit.refused;
  // ... and without it RANSAC finds no s > 0 sample.
  AffineAlignmentOptions no_rank = o;
  no_rank.min_rank_correlation_z = -1e9;
  fit = FitAffine(c, no_rank, &rng);
  EXPECT_FALSE(fit.ok);
  EXPECT_NE(fit.refused.find("s > 0"), std::string::npos) << fit.refused;
  AffineAlignment a(o);
  EXPECT_FALSE(a.Update(c).ok);
  EXPECT_FALSE(a.valid());
  EXPECT_EQ(a.num_refused(), 1);
}

TEST(AffineAlignment, SkipsNonFiniteCorrespondences) {
  auto c = Make(30, 0.5, 0.1, 0.0, 0.0, 5);
  c.push_back({std::nan(""), 1.0});
  c.push_back({0.3, std::numeric_limits<double>::infinity()});
  c.push_back({0.3, -1.0});
  std::mt19937_64 rng(1);
  const AffineFit fit = FitAffine(c, AffineAlignmentOptions{}, &rng);
  ASSERT_TRUE(fit.ok) << fit.refused;
  EXPECT_EQ(fit.num_correspondences, 30);
  EXPECT_NEAR(fit.s, 0.5, 1e-9);
}

TEST(AffineAlignment, EmaFollowsEquationFive) {
  AffineAlignmentOptions o;
  o.alpha = 0.25;
  AffineAlignment a(o);
  ASSERT_TRUE(a.Update(Make(50, 1.0, 0.0, 0.0, 0.0, 1)).ok);
  EXPECT_NEAR(a.s(), 1.0, 1e-9);  // the first fit sets the state
  ASSERT_TRUE(a.Update(Make(50, 2.0, 0.2, 0.0, 0.0, 2)).ok);
  EXPECT_NEAR(a.s(), 0.75 * 1.0 + 0.25 * 2.0, 1e-9);
  EXPECT_NEAR(a.t(), 0.25 * 0.2, 1e-9);
  // A refused fit leaves the state alone.
  EXPECT_FALSE(a.Update({}).ok);
  EXPECT_NEAR(a.s(), 1.25, 1e-9);
  a.Reset();
  EXPECT_FALSE(a.valid());
}

TEST(AffineAlignment, OptionsAreValidated) {
  AffineAlignmentOptions o;
  o.alpha = 0.0;
  EXPECT_THROW(AffineAlignment{o}, std::invalid_argument);
  o = AffineAlignmentOptions{};
  o.inlier_ratio = 1.5;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inlier_ratio"), std::string::npos);
  }
}

TEST(VarianceGate, WeightFollowsEquationTwoAndTheThreshold) {
  DepthPriorOptions o;  // gamma 1e4, sigma2_thresh 4e-4
  double var = 0;
  // Samples 0.50, 0.51, 0.49: variance 1e-4 -> w = exp(-1).
  EXPECT_NEAR(GateWeight({0.50, 0.51, 0.49}, o, &var), std::exp(-1.0), 1e-9);
  EXPECT_NEAR(var, 1e-4, 1e-12);
  // Variance 1e-2 > threshold: no prior.
  EXPECT_EQ(GateWeight({0.4, 0.6}, o), 0.0);
  // One sample: nothing to judge by.
  EXPECT_EQ(GateWeight({0.5}, o), 0.0);
  // Gate off: weight 1 whatever the spread.
  o.gate = false;
  EXPECT_EQ(GateWeight({0.4, 0.6}, o), 1.0);
  EXPECT_EQ(GateWeight({}, o), 0.0);
}

}  // namespace
}  // namespace mdevio::depth
