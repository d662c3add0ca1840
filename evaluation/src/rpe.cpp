#include "mdevio/evaluation/rpe.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace mdevio {
namespace evaluation {

constexpr double kRadToDeg = 57.29577951308232;  // 180 / pi

std::vector<std::pair<std::size_t, std::size_t>> PairsByPathDistance(const Trajectory& trajectory,
                                                                     double delta_m) {
  if (!(delta_m > 0.0)) throw std::invalid_argument("RPE delta must be > 0 m");
  std::vector<std::size_t> ids;
  double path = 0.0;
  for (std::size_t i = 1; i < trajectory.size(); ++i) {
    path += (trajectory.p_w_b[i] - trajectory.p_w_b[i - 1]).norm();
    if (path >= delta_m) {
      ids.push_back(i);
      path = 0.0;
    }
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t k = 1; k < ids.size(); ++k) pairs.emplace_back(ids[k - 1], ids[k]);
  return pairs;
}

RpeResult ComputeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options) {
  if (gt.size() != est.size()) {
    throw std::invalid_argument("ComputeRpe: trajectories are not associated (" +
                                std::to_string(gt.size()) + " vs " + std::to_string(est.size()) +
                                " poses)");
  }
  RpeResult result;
  result.pairs = PairsByPathDistance(options.pairs_from_gt ? gt : est, options.delta_m);
  for (const auto& [i, j] : result.pairs) {
    const Eigen::Isometry3d Q_ij = gt.Pose(i).inverse() * gt.Pose(j);
    const Eigen::Isometry3d P_ij = est.Pose(i).inverse() * est.Pose(j);
    const Eigen::Isometry3d E = Q_ij.inverse() * P_ij;
    result.translation_errors_m.push_back(E.translation().norm());
    result.rotation_errors_deg.push_back(Eigen::AngleAxisd(E.linear()).angle() * kRadToDeg);
  }
  result.translation_m = ComputeStatistics(result.translation_errors_m);
  result.rotation_deg = ComputeStatistics(result.rotation_errors_deg);
  return result;
}

}  // namespace evaluation
}  // namespace mdevio
