// Variance gate (paper section 3.3, eq. 2): a track whose aligned depth predictions disagree over
// the window gets no depth prior; otherwise its prior is weighted by w_gate = exp(-gamma sigma^2).
// Header-only; the weight function itself is WGate in factors/depth_prior_factor.h.
#pragma once

#include <cmath>
#include <vector>

#include "mdevio/depth/depth_prior_options.h"
#include "mdevio/factors/depth_prior_factor.h"

namespace mdevio::depth {

// Unbiased sample variance (n - 1); NaN for fewer than 2 finite values. Non-finite values are
// skipped.
inline double SampleVariance(const std::vector<double>& v) {
  double sum = 0.0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      sum += x;
      ++n;
    }
  if (n < 2) return std::nan("");
  const double mean = sum / n;
  double ss = 0.0;
  for (double x : v)
    if (std::isfinite(x)) ss += (x - mean) * (x - mean);
  return ss / (n - 1);
}

// w_gate of a track from its aligned predictions (inverse depth, 1/m, all in one camera): 0 when
// the track has fewer than min_gate_samples finite predictions or sigma^2 > sigma2_thresh;
// exp(-gamma sigma^2) otherwise; 1 with the gate off (given at least one prediction).
inline double GateWeight(const std::vector<double>& aligned, const DepthPriorOptions& o,
                         double* sigma2 = nullptr) {
  int n = 0;
  for (double x : aligned) n += std::isfinite(x) ? 1 : 0;
  const double var = SampleVariance(aligned);
  if (sigma2) *sigma2 = var;
  if (!o.gate) return n > 0 ? 1.0 : 0.0;
  if (n < o.min_gate_samples || !std::isfinite(var)) return 0.0;
  return WGate(var, o.sigma2_thresh, o.gamma);
}

}  // namespace mdevio::depth
