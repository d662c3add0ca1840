#pragma once
// Relative pose error over fixed distance steps, evo's "delta in meters, consecutive pairs":
//   pair indices: walk the path of one trajectory (RpeOptions::pairs_from_gt) accumulating
//   segment lengths; each time the sum reaches delta_m, record the index and restart the sum.
//   Consecutive recorded indices form the pairs (i, j). (The first recorded index is the first pose at >= delta_m
//   from the start, not pose 0.)
//   error of a pair: E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), Q ground truth, P estimate;
//   translation error |t(E)| [m], rotation error angle(R(E)) [deg].
// RPE does not depend on a rigid transform of the estimate, but does on its scale.

#include <utility>
#include <vector>

#include "mdevio/evaluation/statistics.h"
#include "mdevio/evaluation/trajectory.h"

namespace mdevio {
namespace evaluation {

struct RpeOptions {
  double delta_m = 10.0;
  // true: pairs from the ground-truth path, so that the estimate's scale and jitter do not move
  // the pairs. false: from the estimate's path, which is evo's default (without
  // --pairs_from_reference) and what its stored KITTI 00 results used (test_evo_oracle).
  bool pairs_from_gt = true;
};

struct RpeResult {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  ErrorStatistics translation_m;
  ErrorStatistics rotation_deg;
  std::vector<double> translation_errors_m;
  std::vector<double> rotation_errors_deg;
};

// Pair indices as described above (empty if the path is shorter than two steps).
std::vector<std::pair<std::size_t, std::size_t>> PairsByPathDistance(const Trajectory& trajectory,
                                                                     double delta_m);

// gt and est associated pose by pose (equal size). Throws std::invalid_argument on size mismatch
// or delta_m <= 0; no pairs gives a result with count 0.
RpeResult ComputeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options);

}  // namespace evaluation
}  // namespace mdevio
