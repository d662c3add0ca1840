#include "mdevio/evaluation/association.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mdevio {
namespace evaluation {

Association Associate(const Trajectory& gt, const Trajectory& est,
                      const AssociationOptions& options) {
  if (!(options.max_time_diff_s >= 0.0)) {
    throw std::invalid_argument("AssociationOptions::max_time_diff_s must be >= 0");
  }
  Association result;
  if (gt.empty() || est.empty()) return result;

  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  // best_est[g]: the estimate pose currently holding ground-truth pose g.
  std::vector<std::size_t> best_est(gt.size(), kNone);
  std::vector<double> best_dt(gt.size(), std::numeric_limits<double>::infinity());

  std::size_t g = 0;  // both stamp lists increase, so the nearest gt index only moves forward
  for (std::size_t e = 0; e < est.size(); ++e) {
    const double t = est.t_s[e] + options.est_time_offset_s;
    while (g + 1 < gt.size() && std::abs(gt.t_s[g + 1] - t) <= std::abs(gt.t_s[g] - t)) ++g;
    const double dt = std::abs(gt.t_s[g] - t);
    if (dt <= options.max_time_diff_s && dt < best_dt[g]) {
      best_dt[g] = dt;
      best_est[g] = e;
    }
  }
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (best_est[i] != kNone) result.gt_est_indices.emplace_back(i, best_est[i]);
  }

  const double duration = gt.DurationS();
  if (duration > 0.0) {
    double covered = 0.0;
    for (std::size_t k = 1; k < result.gt_est_indices.size(); ++k) {
      const double gap =
          gt.t_s[result.gt_est_indices[k].first] - gt.t_s[result.gt_est_indices[k - 1].first];
      if (gap <= options.max_gap_s) covered += gap;
    }
    result.coverage = std::min(1.0, covered / duration);
  } else {
    result.coverage = result.gt_est_indices.empty() ? 0.0 : 1.0;
  }
  return result;
}

AssociatedTrajectories SelectAssociated(const Trajectory& gt, const Trajectory& est,
                                        const Association& association) {
  AssociatedTrajectories out;
  for (const auto& [i, j] : association.gt_est_indices) {
    if (i >= gt.size() || j >= est.size()) {
      throw std::invalid_argument("SelectAssociated: association index out of range");
    }
    out.gt.push_back(gt.t_s[i], gt.p_w_b[i], gt.q_w_b[i]);
    out.est.push_back(est.t_s[j], est.p_w_b[j], est.q_w_b[j]);
  }
  return out;
}

}  // namespace evaluation
}  // namespace mdevio
