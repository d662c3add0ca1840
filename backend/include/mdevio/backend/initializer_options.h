// Configuration of the visual-inertial initialization (frame-pair selection,
// vision-only SfM, visual-inertial alignment). Defaults follow VINS-Mono's
// behaviour at its reference focal length of 460 px.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mdevio::backend {

struct InitializerOptions {
  // --- frame pair for the five-point step ---
  // Average feature displacement between the pair, in pixels at focal_length_px
  // (VINS-Mono: 30 px at 460 px); rotation is included, as in VINS-Mono.
  double min_parallax_px = 30.0;
  double focal_length_px = 460.0;  // converts normalized coordinates to pixels
  int min_common_features = 20;    // features seen in both frames of the pair
  // After the relative pose is known: mean parallax left once the recovered
  // rotation is compensated. Pure rotation leaves only noise here.
  double min_rotation_compensated_parallax_px = 8.0;

  // --- structure from motion ---
  double ransac_threshold_px = 1.0;  // five-point RANSAC inlier threshold
  double ransac_confidence = 0.999;
  int min_relative_pose_inliers = 15;  // cheirality-checked inliers of recoverPose
  int min_pnp_points = 10;             // triangulated points a frame must see for PnP
  double pixel_sigma_px = 1.0;         // weight of the bundle adjustment residuals
  double ba_huber_px = 3.0;            // robust loss scale, pixels
  int ba_max_iterations = 50;
  // A triangulated point must lie at least this far in front of every camera
  // observing it, in units of the pair baseline (which SfM fixes to 1).
  double min_triangulation_depth = 1e-2;
  // Points reprojecting worse than this after triangulation are not used.
  double max_triangulation_error_px = 10.0;
  // SfM fails if the bundle adjustment RMS reprojection error exceeds this.
  double max_ba_rms_px = 3.0;

  // --- visual-inertial alignment ---
  double gravity_magnitude = 9.81;  // m/s^2
  // |g| from the unconstrained linear solve must be within this of
  // gravity_magnitude, else the solution is implausible (VINS-Mono: 1.0).
  double max_gravity_magnitude_error = 1.0;  // m/s^2
  int gyro_bias_iterations = 2;            // Gauss-Newton steps (re-propagating between)
  double max_gyro_bias = 0.3;              // rad/s; larger estimates are rejected
  int gravity_refinement_iterations = 4;   // 2-DoF tangent refinement steps
  double min_scale = 1e-6;                 // scale at or below this is rejected
  // RMS of the alignment's linear residuals (m and m/s) above this means the
  // visual and inertial motions disagree.
  double max_alignment_rms = 0.1;
  int min_frames = 4;  // frames needed before anything is attempted

  // --- visual-inertial refinement (after a successful alignment) ---
  // A short joint bundle adjustment (IMU factors + reprojection factors, ba held
  // at zero) started from the aligned solution. The linear alignment takes
  // accelerations from second differences of SfM positions, so its scale and
  // gravity carry the SfM noise amplified by 1/dt^2; the joint solve removes most of it.
  bool refine_visual_inertial = true;
  int refine_max_iterations = 10;

  // Throws std::invalid_argument naming the field.
  void Validate() const {
    auto positive = [](double v, const char* name) {
      if (!(std::isfinite(v) && v > 0.0)) {
        std::ostringstream os;
        os << "InitializerOptions." << name << " must be positive and finite (got " << v << ")";
        throw std::invalid_argument(os.str());
      }
    };
    auto non_negative = [](double v, const char* name) {
      if (!(std::isfinite(v) && v >= 0.0)) {
        std::ostringstream os;
        os << "InitializerOptions." << name << " must be non-negative and finite (got " << v
           << ")";
        throw std::invalid_argument(os.str());
      }
    };
    auto at_least = [](int v, int lo, const char* name) {
      if (v < lo) {
        std::ostringstream os;
        os << "InitializerOptions." << name << " must be at least " << lo << " (got " << v << ")";
        throw std::invalid_argument(os.str());
      }
    };
    non_negative(min_parallax_px, "min_parallax_px");
    positive(focal_length_px, "focal_length_px");
    at_least(min_common_features, 5, "min_common_features");
    non_negative(min_rotation_compensated_parallax_px, "min_rotation_compensated_parallax_px");
    positive(ransac_threshold_px, "ransac_threshold_px");
    if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
      throw std::invalid_argument("InitializerOptions.ransac_confidence must be in (0, 1) (got " +
                                  std::to_string(ransac_confidence) + ")");
    }
    at_least(min_relative_pose_inliers, 5, "min_relative_pose_inliers");
    at_least(min_pnp_points, 4, "min_pnp_points");
    positive(pixel_sigma_px, "pixel_sigma_px");
    positive(ba_huber_px, "ba_huber_px");
    at_least(ba_max_iterations, 1, "ba_max_iterations");
    positive(min_triangulation_depth, "min_triangulation_depth");
    positive(max_triangulation_error_px, "max_triangulation_error_px");
    positive(max_ba_rms_px, "max_ba_rms_px");
    positive(gravity_magnitude, "gravity_magnitude");
    positive(max_gravity_magnitude_error, "max_gravity_magnitude_error");
    at_least(gyro_bias_iterations, 1, "gyro_bias_iterations");
    positive(max_gyro_bias, "max_gyro_bias");
    at_least(gravity_refinement_iterations, 1, "gravity_refinement_iterations");
    non_negative(min_scale, "min_scale");
    positive(max_alignment_rms, "max_alignment_rms");
    at_least(min_frames, 3, "min_frames");
    at_least(refine_max_iterations, 1, "refine_max_iterations");
  }
};

}  // namespace mdevio::backend
