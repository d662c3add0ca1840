// Depth-consistency prior r_D (paper eq. 5) on a feature's inverse depth, and
// the variance gate w_gate (paper eq. 2) that sets its stiffness.
//
//   r_D = sqrt(w_D · w_gate) · (lambda - (s · d_mde + t))
//
// lambda: the inverse-depth block [1] (1 / z in the anchor camera frame);
// d_mde: the network's relative inverse depth sampled at the feature in the
// anchor frame; s, t: the affine alignment of the network to metric inverse
// depth; w_D: the depth weight (paper: 300 TartanGround, 100 M3ED); w_gate:
// the feature's confidence from the variance of its predictions.
//
// Two forms:
//   DepthPriorFactor        s, t constants (the EMA state of paper eq. 4,
//                           frozen for the window): SizedCostFunction<1, 1>
//   DepthPriorAffineFactor  [s, t] is a parameter block shared by all priors
//                           of the window: SizedCostFunction<1, 1, 2>
// All blocks are Euclidean. Evaluate returns false for lambda <= 0 or
// non-finite inputs; the constructors throw on invalid weights.
//
// Example:
//   const double w = mdevio::WGate(sigma2, sigma2_thresh);
//   if (w > 0.0)
//     problem.AddResidualBlock(mdevio::DepthPriorFactor::Create(d_mde, s, t, 300.0, w),
//                              nullptr, &inv_depth[k]);
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

namespace mdevio {

constexpr double kDefaultGateGamma = 1e4;  // paper eq. 2, "e.g. gamma = 10^4"

// Paper eq. 2: w_gate = exp(-gamma · sigma2), and 0 (the prior is dropped) when
// sigma2 exceeds sigma2_thresh. sigma2 is the sample variance of the feature's
// aligned inverse-depth predictions over the window. The paper gives no value
// for sigma2_thresh, so the caller must choose it.
inline double WGate(double sigma2, double sigma2_thresh, double gamma = kDefaultGateGamma) {
  if (!(sigma2 >= 0.0) || !std::isfinite(sigma2))
    throw std::invalid_argument("WGate: sigma2 must be finite and >= 0, got " +
                                std::to_string(sigma2));
  if (!(sigma2_thresh >= 0.0))
    throw std::invalid_argument("WGate: sigma2_thresh must be >= 0, got " +
                                std::to_string(sigma2_thresh));
  if (!(gamma >= 0.0) || !std::isfinite(gamma))
    throw std::invalid_argument("WGate: gamma must be finite and >= 0, got " +
                                std::to_string(gamma));
  if (sigma2 > sigma2_thresh) return 0.0;
  return std::exp(-gamma * sigma2);
}

namespace depth_prior_detail {

// sqrt(w_D · w_gate), precomputed once per factor.
inline double SqrtWeight(double w_D, double w_gate) {
  if (!(w_D >= 0.0) || !std::isfinite(w_D))
    throw std::invalid_argument("depth prior: w_D must be finite and >= 0, got " +
                                std::to_string(w_D));
  if (!(w_gate >= 0.0 && w_gate <= 1.0))
    throw std::invalid_argument("depth prior: w_gate must be in [0, 1], got " +
                                std::to_string(w_gate));
  return std::sqrt(w_D * w_gate);
}

inline void CheckFinite(double v, const char* name) {
  if (!std::isfinite(v))
    throw std::invalid_argument(std::string("depth prior: ") + name + " is not finite");
}

}  // namespace depth_prior_detail

// Constant s, t. Scalar-templated residual for AutoDiffCostFunction<.., 1, 1>.
class DepthPriorResidual {
 public:
  DepthPriorResidual(double d_mde, double s, double t, double w_D, double w_gate = 1.0)
      : target_(s * d_mde + t), sqrt_weight_(depth_prior_detail::SqrtWeight(w_D, w_gate)) {
    depth_prior_detail::CheckFinite(d_mde, "d_mde");
    depth_prior_detail::CheckFinite(s, "s");
    depth_prior_detail::CheckFinite(t, "t");
  }

  template <typename T>
  bool operator()(const T* inv_depth, T* residual) const {
    using std::isfinite;
    if (!(inv_depth[0] > T(0)) || !isfinite(inv_depth[0])) return false;
    residual[0] = T(sqrt_weight_) * (inv_depth[0] - T(target_));
    return true;
  }

  static ceres::CostFunction* Create(double d_mde, double s, double t, double w_D,
                                     double w_gate = 1.0) {
    return new ceres::AutoDiffCostFunction<DepthPriorResidual, 1, 1>(
        new DepthPriorResidual(d_mde, s, t, w_D, w_gate));
  }

 private:
  double target_;  // s · d_mde + t
  double sqrt_weight_;
};

// Constant s, t, analytic.
class DepthPriorFactor : public ceres::SizedCostFunction<1, 1> {
 public:
  DepthPriorFactor(double d_mde, double s, double t, double w_D, double w_gate = 1.0)
      : target_(s * d_mde + t), sqrt_weight_(depth_prior_detail::SqrtWeight(w_D, w_gate)) {
    depth_prior_detail::CheckFinite(d_mde, "d_mde");
    depth_prior_detail::CheckFinite(s, "s");
    depth_prior_detail::CheckFinite(t, "t");
  }

  static ceres::CostFunction* Create(double d_mde, double s, double t, double w_D,
                                     double w_gate = 1.0) {
    return new DepthPriorFactor(d_mde, s, t, w_D, w_gate);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double lambda = parameters[0][0];
    if (!(lambda > 0.0) || !std::isfinite(lambda)) return false;
    residuals[0] = sqrt_weight_ * (lambda - target_);
    if (jacobians && jacobians[0]) jacobians[0][0] = sqrt_weight_;
    return true;
  }

  double sqrt_weight() const { return sqrt_weight_; }

 private:
  double target_;
  double sqrt_weight_;
};

// [s, t] as a block. Scalar-templated residual for AutoDiffCostFunction<.., 1, 1, 2>.
class DepthPriorAffineResidual {
 public:
  DepthPriorAffineResidual(double d_mde, double w_D, double w_gate = 1.0)
      : d_mde_(d_mde), sqrt_weight_(depth_prior_detail::SqrtWeight(w_D, w_gate)) {
    depth_prior_detail::CheckFinite(d_mde, "d_mde");
  }

  template <typename T>
  bool operator()(const T* inv_depth, const T* affine, T* residual) const {
    using std::isfinite;
    if (!(inv_depth[0] > T(0)) || !isfinite(inv_depth[0]) || !isfinite(affine[0]) ||
        !isfinite(affine[1]))
      return false;
    residual[0] = T(sqrt_weight_) * (inv_depth[0] - (affine[0] * T(d_mde_) + affine[1]));
    return true;
  }

  static ceres::CostFunction* Create(double d_mde, double w_D, double w_gate = 1.0) {
    return new ceres::AutoDiffCostFunction<DepthPriorAffineResidual, 1, 1, 2>(
        new DepthPriorAffineResidual(d_mde, w_D, w_gate));
  }

 private:
  double d_mde_;
  double sqrt_weight_;
};

// [s, t] as a block, analytic.
class DepthPriorAffineFactor : public ceres::SizedCostFunction<1, 1, 2> {
 public:
  DepthPriorAffineFactor(double d_mde, double w_D, double w_gate = 1.0)
      : d_mde_(d_mde), sqrt_weight_(depth_prior_detail::SqrtWeight(w_D, w_gate)) {
    depth_prior_detail::CheckFinite(d_mde, "d_mde");
  }

  static ceres::CostFunction* Create(double d_mde, double w_D, double w_gate = 1.0) {
    return new DepthPriorAffineFactor(d_mde, w_D, w_gate);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double lambda = parameters[0][0];
    const double s = parameters[1][0], t = parameters[1][1];
    if (!(lambda > 0.0) || !std::isfinite(lambda) || !std::isfinite(s) || !std::isfinite(t))
      return false;
    residuals[0] = sqrt_weight_ * (lambda - (s * d_mde_ + t));
    if (jacobians) {
      if (jacobians[0]) jacobians[0][0] = sqrt_weight_;
      if (jacobians[1]) {
        jacobians[1][0] = -sqrt_weight_ * d_mde_;
        jacobians[1][1] = -sqrt_weight_;
      }
    }
    return true;
  }

  double sqrt_weight() const { return sqrt_weight_; }

 private:
  double d_mde_;
  double sqrt_weight_;
};

}  // namespace mdevio
