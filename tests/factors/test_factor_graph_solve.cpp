// End-to-end use of factors/ alone: the example's window converges to ground truth from a
// perturbed start, with and without the depth and ordinal factors.
#include <gtest/gtest.h>

#include "factor_graph_demo.h"

namespace mdevio::demo {
namespace {

// Noise-free observations and network: the optimum is the ground truth, so every factor
// must agree with the simulated geometry and the solver must reach it from the perturbed
// start (10 cm, 2 deg, 30 % inverse depth, 0.1 m/s).
TEST(FactorGraphSolve, NoiseFreeConvergesToGroundTruth) {
  for (unsigned seed : {1u, 2u, 3u}) {
    DemoOptions opt;
    opt.seed = seed;
    opt.pixel_sigma_px = 0.0;
    opt.depth_noise_rel = 0.0;
    const DemoResult r = RunFactorGraphDemo(opt);
    SCOPED_TRACE(r.solver_report);
    EXPECT_TRUE(r.converged);
    EXPECT_GT(r.num_reprojection, 200);
    EXPECT_GT(r.num_depth_priors, 40);
    EXPECT_GT(r.num_ordinal, 10);
    EXPECT_GT(r.position_rmse_initial_m, 0.05);
    EXPECT_LT(r.position_rmse_final_m, 1e-4);
    EXPECT_LT(r.rotation_max_final_deg, 1e-3);
    EXPECT_LT(r.velocity_rmse_final, 1e-4);
    EXPECT_LT(r.inverse_depth_rel_rmse_final, 1e-4);
    EXPECT_NEAR(r.s_est, r.s_true, 1e-4 * r.s_true);
    EXPECT_NEAR(r.t_est, r.t_true, 1e-5);
  }
}

// 0.5 px pixel noise and 3 % network noise: the estimate is as good as the data allows.
// Bounds are about 2x the worst of seeds 1-10 (position 1.5-23 mm, velocity 3-40 mm/s,
// rotation 0.05-0.12 deg from the 0.002 rad/s gyro-bias prior, inverse depth 2-3 %).
// Measured, seeds 1-3: position <= 6.8 mm, rotation <= 0.115 deg, velocity <= 11 mm/s,
// inverse depth <= 3.1 % (0.20 of the initial), scale <= 1.7 %. Seeds 1-30 bar 28: worst
// 30 mm, 0.154 deg, 51 mm/s, 4.7 % (seed 29; 1.3x), 0.28 of the initial (seed 29; 1.08x),
// 3.7 %. Seed 28 is no noise tail: Ceres steps fail to evaluate and the solve stops at
// 0.11 m, 19 % inverse depth (reported; the demo, not these bounds, needs the fix).
TEST(FactorGraphSolve, NoisyConvergesNearGroundTruth) {
  for (unsigned seed : {1u, 2u, 3u}) {
    DemoOptions opt;
    opt.seed = seed;
    const DemoResult r = RunFactorGraphDemo(opt);
    SCOPED_TRACE(r.solver_report);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(r.position_rmse_final_m, 0.05);
    EXPECT_LT(r.rotation_max_final_deg, 0.25);
    EXPECT_LT(r.velocity_rmse_final, 0.08);
    EXPECT_LT(r.inverse_depth_rel_rmse_final, 0.06);
    EXPECT_LT(r.inverse_depth_rel_rmse_final, 0.3 * r.inverse_depth_rel_rmse_initial);
    EXPECT_NEAR(r.s_est, r.s_true, 0.1 * r.s_true);
  }
}

TEST(FactorGraphSolve, VisualInertialOnlyConverges) {
  DemoOptions opt;
  opt.use_depth_priors = false;
  opt.use_ordinal = false;
  opt.pixel_sigma_px = 0.0;
  const DemoResult r = RunFactorGraphDemo(opt);
  EXPECT_TRUE(r.converged) << r.solver_report;
  EXPECT_EQ(r.num_depth_priors, 0);
  EXPECT_EQ(r.num_ordinal, 0);
  EXPECT_LT(r.position_rmse_final_m, 1e-4);
  EXPECT_LT(r.rotation_max_final_deg, 1e-3);
}

}  // namespace
}  // namespace mdevio::demo
