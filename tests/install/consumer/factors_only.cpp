// Header-only use of mdevio::factors: the depth prior and ordinal hinge residuals at a point
// where their values are known by hand.
#include <cmath>
#include <cstdio>

#include "mdevio/factors/depth_prior_factor.h"
#include "mdevio/factors/ordinal_hinge_factor.h"

int main() {
  // r_D = sqrt(w_D w_gate) (lambda - (s d + t)) = 2 (1.6 - 1.1) = 1.0
  const mdevio::DepthPriorFactor prior(/*d_mde=*/0.5, /*s=*/2.0, /*t=*/0.1, /*w_D=*/4.0);
  const double lambda = 1.6;
  const double* prior_params[] = {&lambda};
  double r_d = 0.0;
  if (!prior.Evaluate(prior_params, &r_d, nullptr) || std::abs(r_d - 1.0) > 1e-12) {
    std::fprintf(stderr, "factors_only: depth prior residual %.17g, expected 1\n", r_d);
    return 1;
  }
  // The order is violated: r_O = sqrt(4) (1.5 - 0.98 * 1.0) = 1.04.
  mdevio::OrdinalHingeParams op;
  op.w_O = 4.0;
  const mdevio::OrdinalHingeFactor hinge(op);
  const double lambda_i = 1.0, lambda_j = 1.5;
  const double* hinge_params[] = {&lambda_i, &lambda_j};
  double r_o = 0.0;
  if (!hinge.Evaluate(hinge_params, &r_o, nullptr) || std::abs(r_o - 1.04) > 1e-12) {
    std::fprintf(stderr, "factors_only: ordinal residual %.17g, expected 1.04\n", r_o);
    return 1;
  }
  std::printf("factors_only: r_D %.3f, r_O %.3f\n", r_d, r_o);
  return 0;
}
