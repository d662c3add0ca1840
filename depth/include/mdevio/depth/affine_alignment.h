// Affine alignment of a relative inverse-depth network to the estimator's metric inverse depth
// (paper section 3.5): lambda ~ s * d + t with s > 0.
//
// Per solve: correspondences (d_i network value, lambda_i triangulated inverse depth) over the
// window; RANSAC on 2-point samples keeps only s > 0 hypotheses and scores by relative inlier
// count; the inliers get a closed-form least-squares fit (unweighted: a triangulated inverse
// depth has about the same absolute error at any depth); the fit updates the state by an EMA
// (eq. 4). A fit is refused, with the reason, when there are too few correspondences or inliers,
// s <= 0, or the network's values do not order the features as the geometry does (a map
// unrelated to the scene still fits s ~ 0, t ~ mean; the rank-correlation test catches it).
//
// Thread safety: none (one owner; RANSAC's sampler is a member, so runs repeat).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "mdevio/depth/depth_prior_options.h"

namespace mdevio::depth {

struct DepthCorrespondence {
  double d = 0.0;       // network value (relative inverse depth)
  double lambda = 0.0;  // the estimator's inverse depth, 1/m (> 0)
};

struct AffineFit {
  bool ok = false;
  double s = 0.0, t = 0.0;
  int num_correspondences = 0;
  int num_inliers = 0;
  double rank_correlation = 0.0;  // Spearman's rho of (d, lambda) over the correspondences
  std::string refused;  // why not ok
};

// One RANSAC + least-squares fit. Non-finite or non-positive-lambda correspondences are
// skipped (not counted).
AffineFit FitAffine(const std::vector<DepthCorrespondence>& c, const AffineAlignmentOptions& o,
                    std::mt19937_64* rng);

// The least-squares step alone on the given correspondences; ok false
// when degenerate (fewer than 2 distinct d) or s <= 0.
AffineFit FitAffineLeastSquares(const std::vector<DepthCorrespondence>& c);

// Spearman's rank correlation of d and lambda (ties share their mean rank); 0 below 3 points.
double RankCorrelation(const std::vector<DepthCorrespondence>& c);

class AffineAlignment {
 public:
  explicit AffineAlignment(const AffineAlignmentOptions& options);  // validates

  // Fits the correspondences and, when the fit is accepted, moves (s, t) by the EMA (the first
  // accepted fit sets them). Returns the fit (ok false: the state is unchanged).
  AffineFit Update(const std::vector<DepthCorrespondence>& c);
  void Reset();

  bool valid() const { return valid_; }
  double s() const { return s_; }
  double t() const { return t_; }
  double Apply(double d) const { return s_ * d + t_; }
  int num_updates() const { return num_updates_; }
  int num_refused() const { return num_refused_; }

 private:
  AffineAlignmentOptions options_;
  std::mt19937_64 rng_;
  bool valid_ = false;
  double s_ = 1.0, t_ = 0.0;
  int num_updates_ = 0, num_refused_ = 0;
};

}  // namespace mdevio::depth
