#include "mdevio/evaluation/ate.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace mdevio {
namespace evaluation {

constexpr double kRadToDeg = 57.29577951308232;  // 180 / pi

AteResult ComputeAte(const Trajectory& gt, const Trajectory& est, const AlignmentOptions& options) {
  if (gt.size() != est.size()) {
    throw std::invalid_argument("ComputeAte: trajectories are not associated (" +
                                std::to_string(gt.size()) + " vs " + std::to_string(est.size()) +
                                " poses)");
  }
  if (gt.empty()) throw std::invalid_argument("ComputeAte: no associated poses");

  AteResult result;
  result.alignment = Align(gt.p_w_b, est.p_w_b, options);
  const Eigen::Quaterniond q_align(result.alignment.R);
  result.translation_errors_m.reserve(gt.size());
  result.rotation_errors_deg.reserve(gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    result.translation_errors_m.push_back((gt.p_w_b[i] - result.alignment * est.p_w_b[i]).norm());
    const Eigen::Quaterniond dq = gt.q_w_b[i].conjugate() * (q_align * est.q_w_b[i]);
    result.rotation_errors_deg.push_back(Eigen::AngleAxisd(dq.normalized()).angle() * kRadToDeg);
  }
  result.translation_m = ComputeStatistics(result.translation_errors_m);
  result.rotation_deg = ComputeStatistics(result.rotation_errors_deg);
  return result;
}

}  // namespace evaluation
}  // namespace mdevio
