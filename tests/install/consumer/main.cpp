// mdevio::factors together with the compiled libraries: the depth library's affine fit feeds a
// depth prior, and the backend's default options validate.
#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

#include "mdevio/backend/estimator_options.h"
#include "mdevio/depth/affine_alignment.h"
#include "mdevio/depth/variance_gate.h"
#include "mdevio/factors/depth_prior_factor.h"

int main() {
  try {
    mdevio::backend::EstimatorOptions().Validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: default EstimatorOptions invalid: %s\n", e.what());
    return 1;
  }

  // Exact correspondences on lambda = 0.5 d + 0.2: the fit must recover (0.5, 0.2).
  std::vector<mdevio::depth::DepthCorrespondence> c;
  for (double d : {0.1, 0.4, 0.7, 1.3, 2.0}) c.push_back({d, 0.5 * d + 0.2});
  const mdevio::depth::AffineFit fit = mdevio::depth::FitAffineLeastSquares(c);
  if (!fit.ok || std::abs(fit.s - 0.5) > 1e-9 || std::abs(fit.t - 0.2) > 1e-9) {
    std::fprintf(stderr, "consumer: fit ok %d s %.12g t %.12g, expected (0.5, 0.2)\n", fit.ok,
                 fit.s, fit.t);
    return 1;
  }

  // Gate of identical predictions: variance 0, weight 1; the prior then vanishes at the
  // aligned value.
  const double w_gate =
      mdevio::depth::GateWeight({0.3, 0.3, 0.3}, mdevio::depth::DepthPriorOptions{});
  const mdevio::DepthPriorFactor prior(/*d_mde=*/1.0, fit.s, fit.t, /*w_D=*/300.0, w_gate);
  const double lambda = 0.7;
  const double* params[] = {&lambda};
  double r = 1.0;
  if (w_gate != 1.0 || !prior.Evaluate(params, &r, nullptr) || std::abs(r) > 1e-9) {
    std::fprintf(stderr, "consumer: w_gate %.12g, residual %.12g, expected 1 and 0\n", w_gate, r);
    return 1;
  }
  std::printf("consumer: s %.3f t %.3f w_gate %.1f r_D %.1e\n", fit.s, fit.t, w_gate, r);
  return 0;
}
