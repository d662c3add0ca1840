// Scalar uniform B-spline of any degree with exact first and second derivatives, and a
// least-squares fit to samples. Degree 5 (quintic) gives C4 curves: accelerations that are
// themselves smooth, as an IMU simulation needs.
#pragma once

#include <cstddef>
#include <vector>

namespace mdevio::sim {

class UniformBSpline {
 public:
  UniformBSpline() = default;
  // Segment i covers [t_start + i dt, t_start + (i + 1) dt) and uses ctrl[i .. i + degree],
  // so the curve is defined on [t_start, t_start + (ctrl.size() - degree) dt].
  UniformBSpline(double t_start_s, double dt_s, int degree, std::vector<double> ctrl);

  // Least-squares fit to (t, value) samples with knot spacing dt_s, plus a small penalty
  // on second differences of the control points (smoothing_weight) that keeps
  // knots without data well-posed.
  static UniformBSpline Fit(const std::vector<double>& t_s, const std::vector<double>& values, double dt_s,
                            int degree, double smoothing_weight);

  double Evaluate(double t_s, double* d1 = nullptr, double* d2 = nullptr) const;

  double t_start() const { return t_start_; }
  double t_end() const { return t_start_ + static_cast<double>(ctrl_.size() - static_cast<std::size_t>(degree_)) * dt_; }
  int degree() const { return degree_; }
  const std::vector<double>& ctrl() const { return ctrl_; }

  // The degree+1 blending weights of a segment at local parameter u in [0, 1).
  static void Blend(int degree, double u, double* w);

 private:
  double t_start_ = 0;
  double dt_ = 1;
  int degree_ = 5;
  std::vector<double> ctrl_;
};

}  // namespace mdevio::sim
