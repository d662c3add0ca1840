#pragma once
// Aligning an estimate to ground truth: the transform S with p_gt ≈ S(p_est) = s R p_est + t,
// least squares over associated positions.
//
//   kSim3   : scale, rotation, translation (Eigen::umeyama with scaling) — the paper's ATE.
//   kSE3    : rotation and translation (Eigen::umeyama without scaling) — evo_ape -a.
//   kPosYaw : rotation about world z and translation, s = 1 — gravity makes roll and pitch
//             observable for VIO, so rpg_trajectory_evaluation and OpenVINS' ov_eval fix them.
//             Closed form: yaw = atan2(sum(x_e y_g - y_e x_g), sum(x_e x_g + y_e y_g)) over
//             centred points, then t = mean_g - Rz mean_e.
//   kNone   : identity.
// num_poses > 0 aligns on the first num_poses associated poses only (evo's --n_to_align).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mdevio/evaluation/trajectory.h"

namespace mdevio {
namespace evaluation {

enum class AlignmentType { kNone, kSE3, kSim3, kPosYaw };

// "none", "se3", "sim3", "posyaw" -> type; throws std::invalid_argument otherwise.
AlignmentType ParseAlignmentType(const std::string& name);
std::string ToString(AlignmentType type);

struct AlignmentOptions {
  AlignmentType type = AlignmentType::kSim3;
  int num_poses = -1;  // <= 0: all
};

struct Similarity3 {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
};

// Throws std::invalid_argument if the inputs differ in size or have too few points (3 for
// Sim(3)/SE(3), 2 for position+yaw) or are degenerate (all points coincide).
Similarity3 Align(const std::vector<Eigen::Vector3d>& p_gt,
                  const std::vector<Eigen::Vector3d>& p_est, const AlignmentOptions& options);

// S applied to a whole trajectory: positions S(p), orientations R q (scale leaves them alone).
Trajectory Transformed(const Trajectory& trajectory, const Similarity3& S);

}  // namespace evaluation
}  // namespace mdevio
