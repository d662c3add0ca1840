// Drop-in use of mdevio::factors: builds a small visual-inertial window (IMU,
// inverse-depth reprojection, depth-consistency priors with a jointly estimated affine
// [s, t], ordinal hinges), solves it from a perturbed start and reports the errors.
//
//   factor_graph_demo [--no-depth] [--no-ordinal] [--seed N] [--verbose]
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "factor_graph_demo.h"

int main(int argc, char** argv) {
  mdevio::demo::DemoOptions opt;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--no-depth")) {
      opt.use_depth_priors = false;
    } else if (!std::strcmp(argv[i], "--no-ordinal")) {
      opt.use_ordinal = false;
    } else if (!std::strcmp(argv[i], "--verbose")) {
      opt.verbose = true;
    } else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) {
      opt.seed = static_cast<unsigned>(std::strtoul(argv[++i], nullptr, 10));
    } else {
      std::cerr << "usage: " << argv[0] << " [--no-depth] [--no-ordinal] [--seed N] [--verbose]\n"
                << "unknown argument: " << argv[i] << "\n";
      return 2;
    }
  }
  const mdevio::demo::DemoResult r = mdevio::demo::RunFactorGraphDemo(opt);
  std::printf("factor_graph_demo: %d keyframes, %d IMU factors, %d reprojection, %d depth priors, "
              "%d ordinal hinges\n",
              opt.num_keyframes, r.num_imu_factors, r.num_reprojection, r.num_depth_priors,
              r.num_ordinal);
  std::printf("  solver: %s\n", r.solver_report.c_str());
  std::printf("  position RMSE       %.4f m -> %.5f m\n", r.position_rmse_initial_m,
              r.position_rmse_final_m);
  std::printf("  inverse depth error %.2f %% -> %.3f %% (relative RMSE)\n",
              100 * r.inverse_depth_rel_rmse_initial, 100 * r.inverse_depth_rel_rmse_final);
  std::printf("  max rotation error  %.4f deg, velocity RMSE %.5f m/s\n", r.rotation_max_final_deg,
              r.velocity_rmse_final);
  if (opt.use_depth_priors)
    std::printf("  affine (s, t)       (%.4f, %.4f), true (%.4f, %.4f)\n", r.s_est, r.t_est,
                r.s_true, r.t_true);
  return r.converged ? 0 : 1;
}
