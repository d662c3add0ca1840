// Ordinal-pair selection (paper section 3.6): a sparse set of feature pairs whose depth order the
// network states reliably, for the hinge r_O (factors/ordinal_hinge_factor.h).
//
// In the current frame, a pair (i, j) is a candidate when
//   (i) locality: pixel distance < tau_dist_px,
//  (ii) margin: |d_i - d_j| > eta * max(d_i, d_j)   (d: the network's inverse depth),
// (iii) temporal stability: the sign of d_i - d_j is the same in every earlier frame that saw
//       both (one reversal rejects the pair),
// and both features share a `group`: the estimator passes the anchor frame, because r_O compares
// the two inverse-depth states directly, which is meaningful only in one camera.
// Candidates are taken nearest first (ties by ids, so the choice is deterministic), at most
// max_pairs_per_feature per feature and max_ordinal_pairs in all.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include <Eigen/Core>

#include "mdevio/depth/depth_prior_options.h"

namespace mdevio::depth {

struct OrdinalCandidate {
  int64_t id = -1;
  int64_t group = 0;  // pairs only form within a group
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double d = 0.0;  // network inverse depth in the current frame (finite, > 0)
};

struct OrdinalPair {
  int64_t near_id = -1;  // larger network inverse depth: nearer
  int64_t far_id = -1;
  double pixel_distance = 0.0;
};

// earlier: per earlier frame, feature id -> network inverse depth there (finite values only).
std::vector<OrdinalPair> SelectOrdinalPairs(const std::vector<OrdinalCandidate>& current,
                                            const std::vector<std::map<int64_t, double>>& earlier,
                                            const DepthPriorOptions& options);

}  // namespace mdevio::depth
