// Pair-wise ordinal depth hinge r_O (paper eq. 6) between two features seen in
// the same frame, where the network says feature i is nearer than feature j
// (inverse depths lambda_i > lambda_j).
//
//   r_O = sqrt(w_O) · max(0, (lambda_j + eps) - lambda_i),  eps = eps_ratio · lambda_i
//       = sqrt(w_O) · max(0, h),  h = lambda_j - (1 - eps_ratio) · lambda_i
//
// Blocks: lambda_i [1], lambda_j [1] (Euclidean). w_O: the ordinal weight
// (paper: 10); eps_ratio = 0.02 as in the paper (the adaptive margin).
// When violated (h > 0): d r / d lambda_i = -sqrt(w_O) · (1 - eps_ratio),
//                        d r / d lambda_j =  sqrt(w_O).
//
// At the kink (h == 0 exactly) both Jacobians are 0, i.e. the inactive branch:
// the order holds there, and a satisfied constraint should add nothing. r = 0
// and r^2 is C1, so the gradient J^T r is 0 whichever slope is used; the choice
// only changes the Gauss-Newton Hessian J^T J. The active slope would make it
// a two-sided spring for that step and resist moves that satisfy the order
// more strongly, which the one-sided hinge must not do. The templated functor
// (`h > 0` branch) gives the same derivative, so analytic and AutoDiff agree
// everywhere, the kink included.
//
// Evaluate returns false for lambda <= 0 or non-finite inputs.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

namespace mdevio {

struct OrdinalHingeParams {
  double w_O = 10.0;        // weight of r_O^2 (paper: 10)
  double eps_ratio = 0.02;  // eps = eps_ratio · lambda_i (paper: 0.02)
};

namespace ordinal_detail {
inline void CheckParams(const OrdinalHingeParams& p) {
  if (!(p.w_O >= 0.0) || !std::isfinite(p.w_O))
    throw std::invalid_argument("OrdinalHingeParams.w_O must be finite and >= 0, got " +
                                std::to_string(p.w_O));
  if (!(p.eps_ratio >= 0.0 && p.eps_ratio < 1.0))
    throw std::invalid_argument("OrdinalHingeParams.eps_ratio must be in [0, 1), got " +
                                std::to_string(p.eps_ratio));
}
}  // namespace ordinal_detail

// Scalar-templated residual for ceres::AutoDiffCostFunction<.., 1, 1, 1>.
class OrdinalHingeResidual {
 public:
  explicit OrdinalHingeResidual(const OrdinalHingeParams& params = {})
      : sqrt_w_O_((ordinal_detail::CheckParams(params), std::sqrt(params.w_O))),
        keep_i_(1.0 - params.eps_ratio) {}

  template <typename T>
  bool operator()(const T* lambda_i, const T* lambda_j, T* residual) const {
    using std::isfinite;
    if (!(lambda_i[0] > T(0)) || !(lambda_j[0] > T(0)) || !isfinite(lambda_i[0]) ||
        !isfinite(lambda_j[0]))
      return false;
    const T h = lambda_j[0] - T(keep_i_) * lambda_i[0];
    residual[0] = h > T(0) ? T(sqrt_w_O_) * h : T(0);
    return true;
  }

  static ceres::CostFunction* Create(const OrdinalHingeParams& params = {}) {
    return new ceres::AutoDiffCostFunction<OrdinalHingeResidual, 1, 1, 1>(
        new OrdinalHingeResidual(params));
  }

 private:
  double sqrt_w_O_;
  double keep_i_;  // 1 - eps_ratio
};

// Analytic version of the same residual.
class OrdinalHingeFactor : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  explicit OrdinalHingeFactor(const OrdinalHingeParams& params = {})
      : sqrt_w_O_((ordinal_detail::CheckParams(params), std::sqrt(params.w_O))),
        keep_i_(1.0 - params.eps_ratio) {}

  static ceres::CostFunction* Create(const OrdinalHingeParams& params = {}) {
    return new OrdinalHingeFactor(params);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double lambda_i = parameters[0][0], lambda_j = parameters[1][0];
    if (!(lambda_i > 0.0) || !(lambda_j > 0.0) || !std::isfinite(lambda_i) ||
        !std::isfinite(lambda_j))
      return false;
    const double h = lambda_j - keep_i_ * lambda_i;
    const bool active = h > 0.0;  // h == 0: inactive branch, see header comment
    residuals[0] = active ? sqrt_w_O_ * h : 0.0;
    if (jacobians) {
      if (jacobians[0]) jacobians[0][0] = active ? -sqrt_w_O_ * keep_i_ : 0.0;
      if (jacobians[1]) jacobians[1][0] = active ? sqrt_w_O_ : 0.0;
    }
    return true;
  }

 private:
  double sqrt_w_O_;
  double keep_i_;
};

}  // namespace mdevio
