// Visual-inertial alignment: turns an up-to-scale SfM solution into metric
// velocities, gravity and scale using the IMU preintegrations between frames.
//
// Frames: c0 is the SfM reference camera frame; the inputs are camera poses
// T_c0_ck (SfM units) and the camera-IMU extrinsic T_b_c. Body poses follow as
//   R_c0_bk = R_c0_ck R_b_c^T,  s p_c0_bk = s p_c0_ck - R_c0_bk p_b_c  (metric).
//
// Steps (in this order, each with a plausibility check):
//   1. Gyroscope bias: Gauss-Newton on r_k = Log(gamma_k(bg)^-1 R_c0_bk^T R_c0_bk+1)
//      with the preintegrations' first-order bias Jacobian; each step re-propagates
//      every preintegration about the new bias (and ba = 0). |bg| <= max_gyro_bias.
//   2. Linear least squares for x = [v_c0_b0 .. v_c0_bn, g_c0, s] from, per pair
//      i -> j over T seconds (alpha, beta = preintegrated position, velocity):
//        s (p_c0_cj - p_c0_ci) - T v_i - T^2/2 g = R_c0_bi alpha + (R_c0_bj - R_c0_bi) p_b_c
//        v_j - v_i - T g                         = R_c0_bi beta
//      Rejects s <= min_scale and | |g| - gravity_magnitude | > max_gravity_magnitude_error.
//   3. Gravity refinement with |g| fixed: g = G g_hat + B w, B a basis of the tangent
//      plane at g_hat, solved for [v, w, s] and re-normalized, a few iterations.
//      Then v and s are re-solved with g fixed; the RMS of that system's residuals
//      (m, m/s) must stay below max_alignment_rms, and s must stay positive.
// ba is not estimated (zero), as in VINS-Mono's initialization.
//
// Side effect: the preintegrations passed in are re-propagated (step 1) so
// that they match the returned bias; they must not be in use by a solver then.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/backend/initializer_options.h"
#include "mdevio/factors/imu_preintegration.h"

namespace mdevio::backend {

struct GyroBiasResult {
  bool success = false;
  std::string failure_reason;
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();  // rad/s
  double rotation_rms_rad = 0;  // remaining |r_k| RMS after the last step
};

struct AlignmentResult {
  bool success = false;
  std::string failure_reason;
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();             // rad/s
  double scale = 0;                                          // metric / SfM units
  Eigen::Vector3d gravity_c0 = Eigen::Vector3d::Zero();      // refined, |g| = G
  Eigen::Vector3d gravity_c0_linear = Eigen::Vector3d::Zero();  // step 2, before refinement
  double scale_linear = 0;                                   // step 2, before refinement
  std::vector<Eigen::Vector3d> v_c0_b;                       // metric body velocity per frame
  double residual_rms = 0;                                   // step 3 residual RMS
};

// Step 1 alone. q_c0_b[k]: body orientation of frame k from vision;
// preintegrations[k]: frame k-1 -> k (entry 0 unused, may be null).
// Throws std::invalid_argument on mismatched sizes or a null entry k >= 1.
GyroBiasResult EstimateGyroBias(
    const std::vector<Eigen::Quaterniond>& q_c0_b,
    const std::vector<std::shared_ptr<ImuPreintegration>>& preintegrations,
    const InitializerOptions& options);

// Steps 1-3. T_c0_c[k]: SfM camera pose of frame k. Same size rules as above.
AlignmentResult AlignVisualInertial(
    const std::vector<Eigen::Isometry3d>& T_c0_c, const Eigen::Isometry3d& T_b_c,
    const std::vector<std::shared_ptr<ImuPreintegration>>& preintegrations,
    const InitializerOptions& options);

}  // namespace mdevio::backend
