#include "mdevio/depth/depth_prior_options.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mdevio::depth {
namespace {

void Require(bool ok, const char* field, double value, const char* what) {
  if (ok) return;
  std::ostringstream os;
  os << field << " " << what << " (got " << value << ")";
  throw std::invalid_argument(os.str());
}

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

void AffineAlignmentOptions::Validate() const {
  Require(min_correspondences >= 3, "depth.alignment.min_correspondences", min_correspondences,
          "must be >= 3");
  Require(Finite(min_ray_angle_deg) && min_ray_angle_deg >= 0.0 && min_ray_angle_deg < 90.0,
          "depth.alignment.min_ray_angle_deg", min_ray_angle_deg, "must be in [0, 90)");
  Require(ransac_iterations >= 1, "depth.alignment.ransac_iterations", ransac_iterations,
          "must be >= 1");
  Require(Finite(inlier_ratio) && inlier_ratio > 0.0 && inlier_ratio < 1.0,
          "depth.alignment.inlier_ratio", inlier_ratio, "must be in (0, 1)");
  Require(Finite(min_rank_correlation_z), "depth.alignment.min_rank_correlation_z",
          min_rank_correlation_z, "must be finite (a large negative value turns the test off)");
  Require(Finite(min_inlier_fraction) && min_inlier_fraction > 0.0 && min_inlier_fraction <= 1.0,
          "depth.alignment.min_inlier_fraction", min_inlier_fraction, "must be in (0, 1]");
  Require(Finite(alpha) && alpha > 0.0 && alpha <= 1.0, "depth.alignment.alpha", alpha,
          "must be in (0, 1]");
}

void DepthPriorOptions::Validate() const {
  alignment.Validate();
  Require(Finite(sigma2_thresh) && sigma2_thresh >= 0.0, "depth.sigma2_thresh", sigma2_thresh,
          "must be finite and >= 0");
  Require(Finite(gamma) && gamma >= 0.0, "depth.gamma", gamma, "must be finite and >= 0");
  Require(min_gate_samples >= 2, "depth.min_gate_samples", min_gate_samples, "must be >= 2");
  Require(Finite(w_D) && w_D >= 0.0, "depth.w_D", w_D, "must be finite and >= 0");
  Require(Finite(depth_huber) && depth_huber >= 0.0, "depth.depth_huber", depth_huber,
          "must be finite and >= 0");
  Require(Finite(tau_px) && tau_px > 0.0, "depth.tau_px", tau_px, "must be positive");
  Require(Finite(w_O) && w_O >= 0.0, "depth.w_O", w_O, "must be finite and >= 0");
  Require(Finite(tau_dist_px) && tau_dist_px > 0.0, "depth.tau_dist_px", tau_dist_px,
          "must be positive");
  Require(Finite(eta) && eta >= 0.0 && eta < 1.0, "depth.eta", eta, "must be in [0, 1)");
  Require(Finite(eps_ratio) && eps_ratio >= 0.0 && eps_ratio < 1.0, "depth.eps_ratio", eps_ratio,
          "must be in [0, 1)");
  Require(max_ordinal_pairs >= 0, "depth.max_ordinal_pairs", max_ordinal_pairs, "must be >= 0");
  Require(max_pairs_per_feature >= 1, "depth.max_pairs_per_feature", max_pairs_per_feature,
          "must be >= 1");
}

}  // namespace mdevio::depth
