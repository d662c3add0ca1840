// Visual-inertial initialization of the sliding window: picks a frame pair with
// enough parallax, runs vision-only SfM (initial_sfm.h), aligns it with the IMU
// (visual_inertial_alignment.h), optionally refines the aligned solution with a
// short joint bundle adjustment (ImuFactor + ReprojectionFactor, ba held at 0;
// InitializerOptions::refine_visual_inertial) and returns metric,
// gravity-aligned states. Candidate reference frames are tried oldest first;
// the first that passes every step is used.
//
// Output world frame: z up, gravity (0, 0, -gravity_magnitude), origin at the
// body of frames[0], yaw chosen so that body 0 has zero yaw (the yaw of a VIO
// world is unobservable; this fixes it reproducibly).
//
// Usage (the estimator calls it on each new frame until it succeeds):
//   VisualInertialInitializer init(options);
//   InitResult r = init.Initialize(frames, T_b_c);
//   if (!r.success) log(r.failure_reason);  // retry with later frames
//
// Errors: malformed input (null preintegration after the first frame, time
// stamps not increasing, a preintegration whose duration does not match the
// frame spacing, non-finite observations, an invalid extrinsic) throws
// std::invalid_argument naming the frame and field. Input that is merely
// insufficient (too few frames, features or parallax, pure rotation,
// implausible scale or gravity) returns success = false with the reason.
//
// Side effect: on the way, the preintegrations are re-propagated about the
// estimated gyroscope bias (and ba = 0); after a success they match states[k].bg.
// Thread safety: Initialize is const and keeps no state, but it mutates the
// preintegrations it is given; do not share them with a running solver.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/backend/initializer_options.h"
#include "mdevio/factors/imu_preintegration.h"

namespace mdevio::backend {

struct InitFrame {
  int64_t t_ns = 0;
  std::map<int64_t, Eigen::Vector3d> features;  // feature id -> undistorted normalized point (x, y, 1)
  // Preintegration from the previous InitFrame to this one (null for the first).
  std::shared_ptr<mdevio::ImuPreintegration> imu_from_prev;
};

struct InitResult {
  bool success = false;
  std::string failure_reason;
  // One per InitFrame: body pose in world (z up, gravity -z), velocity, biases
  // (ba zero, bg from the gyro-bias step).
  std::vector<mdevio::ImuState> states;
  std::map<int64_t, Eigen::Vector3d> points_w;  // triangulated features, metric, world frame
  double scale = 0;                             // metric scale found for the SfM solution
  Eigen::Vector3d gravity_in_c0 = Eigen::Vector3d::Zero();  // gravity in the SfM reference frame

  // Diagnostics and extras.
  int reference_frame = -1;  // the SfM reference frame l (paired with the newest frame)
  // Depth (z, metres) of each triangulated feature in the camera of the first
  // InitFrame observing it: the anchor for inverse-depth parameterization.
  std::map<int64_t, double> depth_in_first_camera_m;
  double sfm_rms_px = 0;        // bundle adjustment RMS reprojection error
  double alignment_rms = 0;     // visual-inertial alignment residual RMS (m, m/s)
  // Orientation of the SfM reference frame (camera l) in the world.
  Eigen::Matrix3d R_w_c0 = Eigen::Matrix3d::Identity();
  // The linear alignment's answer, before the visual-inertial refinement.
  double scale_linear = 0;
  Eigen::Vector3d gravity_in_c0_linear = Eigen::Vector3d::Zero();
  bool refined = false;            // the joint refinement ran and was kept
  std::string refinement_report;   // Ceres' brief report of that refinement
};

class VisualInertialInitializer {
 public:
  // Throws std::invalid_argument (InitializerOptions::Validate) for bad options.
  explicit VisualInertialInitializer(const InitializerOptions& options);

  InitResult Initialize(const std::vector<InitFrame>& frames, const Eigen::Isometry3d& T_b_c) const;

  const InitializerOptions& options() const { return options_; }

 private:
  InitializerOptions options_;
};

}  // namespace mdevio::backend
