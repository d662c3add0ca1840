#pragma once
// Absolute trajectory error: after aligning the estimate (alignment.h), per associated pose
//   translation error = |p_gt - S(p_est)|                         [m]
//   rotation error    = angle(R_gt^T R S_R R_est)                 [deg]
// The translation error is evo's APE "translation part".

#include <vector>

#include "mdevio/evaluation/alignment.h"
#include "mdevio/evaluation/statistics.h"
#include "mdevio/evaluation/trajectory.h"

namespace mdevio {
namespace evaluation {

struct AteResult {
  Similarity3 alignment;  // applied to the estimate
  ErrorStatistics translation_m;
  ErrorStatistics rotation_deg;
  std::vector<double> translation_errors_m;  // per associated pose
  std::vector<double> rotation_errors_deg;
};

// gt and est are associated pose by pose (equal size, see SelectAssociated). Throws
// std::invalid_argument on size mismatch or an empty input.
AteResult ComputeAte(const Trajectory& gt, const Trajectory& est, const AlignmentOptions& options);

}  // namespace evaluation
}  // namespace mdevio
