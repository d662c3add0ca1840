#pragma once
// Associating estimate poses with ground-truth poses by timestamp.
//
// Nearest neighbour, one to one: each estimate pose proposes its nearest ground-truth pose in time;
// the proposal is kept if |dt| <= max_time_diff_s, and when several estimate poses propose the
// same ground-truth pose only the closest in time is kept (ties: the earlier estimate pose).
// max_time_diff_s plays the role of evo's t_max_diff.
//
// Coverage: the ground-truth time spanned by associated poses, counting the interval between two
// consecutive associated poses only when it is at most max_gap_s, divided by the ground-truth
// duration. An estimator that loses track for 5 s of a 50 s run covers at most 0.9.

#include <cstddef>
#include <utility>
#include <vector>

#include "mdevio/evaluation/trajectory.h"

namespace mdevio {
namespace evaluation {

struct AssociationOptions {
  double max_time_diff_s = 0.01;  // evo's default t_max_diff
  double est_time_offset_s = 0.0;  // added to estimate stamps before matching
  double max_gap_s = 0.5;          // longer gaps between associated poses are not covered
};

struct Association {
  std::vector<std::pair<std::size_t, std::size_t>> gt_est_indices;  // increasing in both
  double coverage = 0.0;  // fraction of ground-truth duration, in [0, 1]
};

Association Associate(const Trajectory& gt, const Trajectory& est,
                      const AssociationOptions& options = AssociationOptions());

// The associated poses as two trajectories of equal length (both keep their own stamps).
struct AssociatedTrajectories {
  Trajectory gt;
  Trajectory est;
};
AssociatedTrajectories SelectAssociated(const Trajectory& gt, const Trajectory& est,
                                        const Association& association);

}  // namespace evaluation
}  // namespace mdevio
