#include "mdevio/backend/estimator_options.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mdevio::backend {
namespace {

void Require(bool ok, const char* field, double value, const char* what) {
  if (ok) return;
  std::ostringstream os;
  os << field << " " << what << " (got " << value << ")";
  throw std::invalid_argument(os.str());
}

void Positive(double value, const char* field) {
  Require(std::isfinite(value) && value > 0.0, field, value, "must be positive and finite");
}

}  // namespace

void FeatureManagerOptions::Validate() const {
  Positive(keyframe_parallax_px, "FeatureManagerOptions.keyframe_parallax_px");
  Require(min_tracked_for_keyframe >= 0, "FeatureManagerOptions.min_tracked_for_keyframe",
          min_tracked_for_keyframe, "must be >= 0");
  Positive(focal_length_px, "FeatureManagerOptions.focal_length_px");
  Require(min_observations >= 2, "FeatureManagerOptions.min_observations", min_observations,
          "must be >= 2");
  Require(std::isfinite(min_triangulation_angle_deg) && min_triangulation_angle_deg >= 0.0,
          "FeatureManagerOptions.min_triangulation_angle_deg", min_triangulation_angle_deg,
          "must be finite and >= 0");
  Positive(min_depth_m, "FeatureManagerOptions.min_depth_m");
  Require(std::isfinite(max_depth_m) && max_depth_m > min_depth_m,
          "FeatureManagerOptions.max_depth_m", max_depth_m, "must be finite and > min_depth_m");
}

void EstimatorOptions::Validate() const {
  Require(window_size >= 2 && window_size <= 100, "EstimatorOptions.window_size", window_size,
          "must be in [2, 100]");
  features.Validate();
  depth.Validate();
  if (linear_solver != "DENSE_SCHUR" && linear_solver != "SPARSE_SCHUR")
    throw std::invalid_argument("EstimatorOptions.linear_solver must be DENSE_SCHUR or "
                                "SPARSE_SCHUR (got '" + linear_solver + "')");
  Require(max_num_iterations >= 1, "EstimatorOptions.max_num_iterations", max_num_iterations,
          "must be >= 1");
  Positive(max_solver_time_s, "EstimatorOptions.max_solver_time_s");
  Require(num_threads >= 1, "EstimatorOptions.num_threads", num_threads, "must be >= 1");
  imu.Validate();
  Positive(huber_loss_px, "EstimatorOptions.huber_loss_px");
  Positive(pixel_sigma_px, "EstimatorOptions.pixel_sigma_px");
  Positive(initial_accel_bias_sigma, "EstimatorOptions.initial_accel_bias_sigma");
  Positive(initial_gyro_bias_sigma, "EstimatorOptions.initial_gyro_bias_sigma");
  Positive(focal_length_px, "EstimatorOptions.focal_length_px");
  Positive(extrinsic_prior_sigma_m, "EstimatorOptions.extrinsic_prior_sigma_m");
  Positive(extrinsic_prior_sigma_deg, "EstimatorOptions.extrinsic_prior_sigma_deg");
  if (!T_b_c.matrix().allFinite())
    throw std::invalid_argument("EstimatorOptions.T_b_c must be finite");
  Require(std::isfinite(td_s), "EstimatorOptions.td_s", td_s, "must be finite");
  Positive(max_abs_td_s, "EstimatorOptions.max_abs_td_s");
  Require(std::abs(td_s) < max_abs_td_s, "EstimatorOptions.td_s", td_s,
          "must be within +-max_abs_td_s");
  Positive(outlier_reprojection_px, "EstimatorOptions.outlier_reprojection_px");
  Require(min_tracked_features >= 0, "EstimatorOptions.min_tracked_features",
          min_tracked_features, "must be >= 0");
  Positive(max_accel_bias, "EstimatorOptions.max_accel_bias");
  Positive(max_gyro_bias, "EstimatorOptions.max_gyro_bias");
  Positive(max_position_jump_m, "EstimatorOptions.max_position_jump_m");
  Positive(max_velocity_jump_mps, "EstimatorOptions.max_velocity_jump_mps");
  Positive(max_rotation_jump_deg, "EstimatorOptions.max_rotation_jump_deg");
  Require(min_features_for_outlier_check >= 1, "EstimatorOptions.min_features_for_outlier_check",
          min_features_for_outlier_check, "must be >= 1");
  Require(max_outlier_fraction > 0.0 && max_outlier_fraction <= 1.0,
          "EstimatorOptions.max_outlier_fraction", max_outlier_fraction, "must be in (0, 1]");
  Require(std::isfinite(max_imu_gap_s) && max_imu_gap_s > 0.0, "EstimatorOptions.max_imu_gap_s",
          max_imu_gap_s, "must be finite and > 0");
  Require(std::isfinite(imu_gap_weight) && imu_gap_weight > 0.0 && imu_gap_weight <= 1.0,
          "EstimatorOptions.imu_gap_weight", imu_gap_weight, "must be in (0, 1]");
  Require(std::isfinite(imu_inconsistency_ratio) && imu_inconsistency_ratio >= 0.0,
          "EstimatorOptions.imu_inconsistency_ratio", imu_inconsistency_ratio,
          "must be finite and >= 0 (0: off)");
  Require(imu_inconsistency_frames >= 1, "EstimatorOptions.imu_inconsistency_frames",
          imu_inconsistency_frames, "must be >= 1");
  Require(std::isfinite(acc_range_mps2) && acc_range_mps2 >= 0.0,
          "EstimatorOptions.acc_range_mps2", acc_range_mps2, "must be finite and >= 0 (0: unknown)");
  Require(std::isfinite(gyr_range_radps) && gyr_range_radps >= 0.0,
          "EstimatorOptions.gyr_range_radps", gyr_range_radps,
          "must be finite and >= 0 (0: unknown)");
  Require(std::isfinite(max_bridge_s) && max_bridge_s >= 0.0, "EstimatorOptions.max_bridge_s",
          max_bridge_s, "must be finite and >= 0");
  Positive(bridge_velocity_sigma_mps, "EstimatorOptions.bridge_velocity_sigma_mps");
  Require(std::isfinite(bridge_velocity_sigma_growth) && bridge_velocity_sigma_growth >= 0.0,
          "EstimatorOptions.bridge_velocity_sigma_growth", bridge_velocity_sigma_growth,
          "must be finite and >= 0");
}

}  // namespace mdevio::backend
