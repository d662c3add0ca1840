#include "mdevio/simulator/uniform_bspline.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

namespace mdevio::sim {

namespace {
constexpr int kMaxDegree = 7;
}

UniformBSpline::UniformBSpline(double t_start_s, double dt_s, int degree, std::vector<double> ctrl)
    : t_start_(t_start_s), dt_(dt_s), degree_(degree), ctrl_(std::move(ctrl)) {
  if (degree_ < 1 || degree_ > kMaxDegree) {
    throw std::invalid_argument("UniformBSpline: degree must be in [1, 7], got " + std::to_string(degree_));
  }
  if (!(dt_ > 0)) throw std::invalid_argument("UniformBSpline: knot spacing must be positive");
  if (ctrl_.size() < static_cast<size_t>(degree_) + 1) {
    throw std::invalid_argument("UniformBSpline: need at least degree + 1 control points, got " +
                                std::to_string(ctrl_.size()));
  }
}

// Cardinal B-spline recursion on integer knots, restricted to the segment [0, 1):
// w^d_j = ((u + d - j) w^{d-1}_{j-1} + (j + 1 - u) w^{d-1}_j) / d.
void UniformBSpline::Blend(int degree, double u, double* w) {
  double prev[kMaxDegree + 1];
  w[0] = 1.0;
  for (int d = 1; d <= degree; ++d) {
    std::copy(w, w + d, prev);
    for (int j = 0; j <= d; ++j) {
      const double left = j >= 1 ? (u + d - j) * prev[j - 1] : 0.0;
      const double right = j < d ? (j + 1 - u) * prev[j] : 0.0;
      w[j] = (left + right) / d;
    }
  }
}

double UniformBSpline::Evaluate(double t_s, double* d1, double* d2) const {
  const int p = degree_;
  const int segments = static_cast<int>(ctrl_.size()) - p;
  const double x = (t_s - t_start_) / dt_;
  const int i = std::clamp(static_cast<int>(std::floor(x)), 0, segments - 1);
  const double u = x - i;  // outside the domain this extrapolates the end segments
  const double* c = ctrl_.data() + i;
  double w[kMaxDegree + 1];
  Blend(p, u, w);
  double v = 0;
  for (int j = 0; j <= p; ++j) v += w[j] * c[j];
  // Derivatives are lower-degree splines on the differences of the control points.
  if (d1) {
    Blend(p - 1, u, w);
    double s = 0;
    for (int j = 0; j < p; ++j) s += w[j] * (c[j + 1] - c[j]);
    *d1 = s / dt_;
  }
  if (d2) {
    double s = 0;
    if (p >= 2) {
      Blend(p - 2, u, w);
      for (int j = 0; j + 1 < p; ++j) s += w[j] * (c[j + 2] - 2.0 * c[j + 1] + c[j]);
    }
    *d2 = s / (dt_ * dt_);
  }
  return v;
}

UniformBSpline UniformBSpline::Fit(const std::vector<double>& t_s, const std::vector<double>& values, double dt_s,
                                   int degree, double smoothing_weight) {
  if (t_s.size() != values.size() || t_s.size() < 2) {
    throw std::invalid_argument("UniformBSpline::Fit: need >= 2 samples and as many times as values");
  }
  const double t0 = t_s.front();
  const double t1 = t_s.back();
  const int segments = std::max(1, static_cast<int>(std::ceil((t1 - t0) / dt_s - 1e-9)));
  const int n = segments + degree;
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  double w[kMaxDegree + 1];
  // Normal equations accumulated directly: each sample touches degree + 1 controls.
  for (size_t k = 0; k < t_s.size(); ++k) {
    const double x = (t_s[k] - t0) / dt_s;
    const int i = std::clamp(static_cast<int>(std::floor(x)), 0, segments - 1);
    Blend(degree, x - i, w);
    for (int a = 0; a <= degree; ++a) {
      rhs[i + a] += w[a] * values[k];
      for (int b = 0; b <= degree; ++b) trip.emplace_back(i + a, i + b, w[a] * w[b]);
    }
  }
  for (int m = 0; m + 2 < n; ++m) {
    const int idx[3] = {m, m + 1, m + 2};
    const double coef[3] = {1.0, -2.0, 1.0};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) trip.emplace_back(idx[a], idx[b], smoothing_weight * coef[a] * coef[b]);
  }
  Eigen::SparseMatrix<double> H(n, n);
  H.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(H);
  if (solver.info() != Eigen::Success) throw std::runtime_error("UniformBSpline::Fit: normal equations are singular");
  const Eigen::VectorXd c = solver.solve(rhs);
  return UniformBSpline(t0, dt_s, degree, std::vector<double>(c.data(), c.data() + n));
}

}  // namespace mdevio::sim
