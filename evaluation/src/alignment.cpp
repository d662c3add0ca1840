#include "mdevio/evaluation/alignment.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace mdevio {
namespace evaluation {

AlignmentType ParseAlignmentType(const std::string& name) {
  if (name == "none") return AlignmentType::kNone;
  if (name == "se3") return AlignmentType::kSE3;
  if (name == "sim3") return AlignmentType::kSim3;
  if (name == "posyaw") return AlignmentType::kPosYaw;
  throw std::invalid_argument("unknown alignment '" + name +
                              "' (expected none, se3, sim3 or posyaw)");
}

std::string ToString(AlignmentType type) {
  switch (type) {
    case AlignmentType::kNone:
      return "none";
    case AlignmentType::kSE3:
      return "se3";
    case AlignmentType::kSim3:
      return "sim3";
    case AlignmentType::kPosYaw:
      return "posyaw";
  }
  return "?";
}

namespace {

Similarity3 AlignPosYaw(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& gt) {
  const Eigen::Vector3d mean_e = est.rowwise().mean();
  const Eigen::Vector3d mean_g = gt.rowwise().mean();
  double sin_sum = 0.0;
  double cos_sum = 0.0;
  for (Eigen::Index i = 0; i < est.cols(); ++i) {
    const Eigen::Vector3d e = est.col(i) - mean_e;
    const Eigen::Vector3d g = gt.col(i) - mean_g;
    sin_sum += e.x() * g.y() - e.y() * g.x();
    cos_sum += e.x() * g.x() + e.y() * g.y();
  }
  if (sin_sum == 0.0 && cos_sum == 0.0) {
    throw std::invalid_argument("position+yaw alignment: horizontal positions are degenerate");
  }
  Similarity3 S;
  S.R = Eigen::AngleAxisd(std::atan2(sin_sum, cos_sum), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  S.t = mean_g - S.R * mean_e;
  return S;
}

}  // namespace

Similarity3 Align(const std::vector<Eigen::Vector3d>& p_gt,
                  const std::vector<Eigen::Vector3d>& p_est, const AlignmentOptions& options) {
  if (p_gt.size() != p_est.size()) {
    throw std::invalid_argument("Align: " + std::to_string(p_gt.size()) +
                                " ground-truth positions but " + std::to_string(p_est.size()) +
                                " estimate positions");
  }
  if (options.type == AlignmentType::kNone) return Similarity3();

  std::size_t n = p_gt.size();
  if (options.num_poses > 0) n = std::min(n, static_cast<std::size_t>(options.num_poses));
  const std::size_t needed = options.type == AlignmentType::kPosYaw ? 2 : 3;
  if (n < needed) {
    throw std::invalid_argument(ToString(options.type) + " alignment needs at least " +
                                std::to_string(needed) + " associated poses, got " +
                                std::to_string(n));
  }
  Eigen::Matrix3Xd est(3, n);
  Eigen::Matrix3Xd gt(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    est.col(i) = p_est[i];
    gt.col(i) = p_gt[i];
  }
  if (options.type == AlignmentType::kPosYaw) return AlignPosYaw(est, gt);

  const Eigen::Vector3d mean_e = est.rowwise().mean();
  if ((est.colwise() - mean_e).squaredNorm() <= 0.0) {
    throw std::invalid_argument(ToString(options.type) +
                                " alignment: all estimate positions coincide");
  }
  const bool with_scale = options.type == AlignmentType::kSim3;
  const Eigen::Matrix4d T = Eigen::umeyama(est, gt, with_scale);
  Similarity3 S;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  // umeyama returns [sR t]; the columns of sR all have norm s.
  S.scale = with_scale ? sR.col(0).norm() : 1.0;
  S.R = sR / S.scale;
  S.t = T.topRightCorner<3, 1>();
  return S;
}

Trajectory Transformed(const Trajectory& trajectory, const Similarity3& S) {
  Trajectory out = trajectory;
  const Eigen::Quaterniond q_S(S.R);
  for (std::size_t i = 0; i < out.size(); ++i) {
    out.p_w_b[i] = S * trajectory.p_w_b[i];
    out.q_w_b[i] = (q_S * trajectory.q_w_b[i]).normalized();
  }
  return out;
}

}  // namespace evaluation
}  // namespace mdevio
