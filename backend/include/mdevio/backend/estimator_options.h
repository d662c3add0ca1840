// Configuration of the sliding-window visual-inertial smoother: one struct with
// defaults (VINS-Mono's values where it has one), passed in, validated once.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "mdevio/depth/depth_prior_options.h"
#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/factors/reprojection_factor.h"

namespace mdevio::backend {

struct FeatureManagerOptions {
  // Keyframe rule (VINS-Mono): the second-newest frame is a keyframe when the
  // average parallax of the features it shares with the third-newest exceeds
  // this, or when fewer than min_tracked_for_keyframe features were tracked.
  double keyframe_parallax_px = 10.0;
  int min_tracked_for_keyframe = 20;
  double focal_length_px = 460.0;  // converts normalized-plane distances to pixels
  // Triangulation: at least this many observations, and the rays must span at
  // least this angle (deg), else depth is too uncertain to start from.
  int min_observations = 2;
  double min_triangulation_angle_deg = 1.0;
  // The one "in front of the camera" threshold of the estimator: triangulation, depth
  // transfer, outlier checks, the pre-solve check and the reprojection factors all use it.
  double min_depth_m = kDefaultMinDepthM;
  double max_depth_m = 200.0;

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct EstimatorOptions {
  int window_size = 10;  // keyframes; the window holds window_size + 1 frames
  FeatureManagerOptions features;

  // Solver (Ceres). Offline (realtime false, the default) the budget per solve is
  // max_num_iterations alone, so the same input gives the same trajectory bit for bit on any
  // machine load. realtime true adds the wall-clock cap max_solver_time_s (VINS-Mono's
  // behaviour for live use): each solve then stops wherever the cap finds it, and results
  // depend on how busy the machine is. num_threads > 1 is not bit-reproducible either: Ceres
  // sums per-thread partial results in a schedule-dependent order.
  std::string linear_solver = "DENSE_SCHUR";  // or SPARSE_SCHUR (SuiteSparse)
  int max_num_iterations = 8;
  bool realtime = false;
  double max_solver_time_s = 0.04;  // used only when realtime
  int num_threads = 1;

  // Measurement models.
  ImuNoiseParams imu;
  double huber_loss_px = 1.0;  // Huber threshold on the whitened residual (sigma units)
  double pixel_sigma_px = 1.5;
  double focal_length_px = 460.0;

  // Prior on the biases at (re-)initialization, 1 sigma (the initializer's
  // biases are rough; the accelerometer bias is otherwise confused with tilt).
  double initial_accel_bias_sigma = 0.1;  // m/s^2
  double initial_gyro_bias_sigma = 0.02;  // rad/s

  // Camera-IMU calibration.
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();
  bool estimate_extrinsic = false;
  // With estimate_extrinsic: the configured T_b_c's uncertainty, 1 sigma, as a prior that
  // stays in the problem (a calibration without one drifts along its weakly observable
  // directions, the translation above all).
  double extrinsic_prior_sigma_m = 0.05;
  double extrinsic_prior_sigma_deg = 3.0;
  // Time offset: IMU time = image time + td. With estimate_td, td_s is the initial value and
  // the reprojection residuals carry td as a state (reprojection_td_factor.h).
  double td_s = 0.0;
  bool estimate_td = false;
  double max_abs_td_s = 0.1;  // bound on the estimate (Ceres box constraint)

  // Outliers: a feature whose mean reprojection error over its observations
  // exceeds this (px at focal_length_px) after a solve is removed.
  double outlier_reprojection_px = 3.0;

  // Failure detection after each solve: a failure means evidence of divergence, not a thin
  // moment. With few tracked features the estimator keeps going on the IMU and what it still
  // tracks while the frontend refills (docs/backend.md, "Failure detection").
  // Divergence: a non-finite state, a bias beyond its bound, the newest state jumping away
  // from the IMU prediction, or a solve after which most features stop fitting.
  double max_accel_bias = 2.5;       // m/s^2, norm
  double max_gyro_bias = 1.0;        // rad/s, norm
  double max_position_jump_m = 5.0;  // newest frame, solution vs IMU prediction
  double max_velocity_jump_mps = 5.0;
  double max_rotation_jump_deg = 50.0;
  double max_outlier_fraction = 0.5;  // of the window's features, removed in one solve
  int min_features_for_outlier_check = 20;  // fewer in the problem: too few to judge the fit
  // Opt-in: also fail when the newest frame tracks fewer features than this (0: off, as
  // VINS-Mono upstream, whose equivalent check is disabled).
  int min_tracked_features = 0;

  // After a failure, the last good state is carried forward by the IMU alone until the
  // estimator re-initializes, and the new world frame is tied to it (yaw and position), so
  // the trajectory continues instead of restarting at the origin. A gap longer than this
  // (dead reckoning drifts quadratically) starts a fresh world frame instead.
  double max_bridge_s = 10.0;
  // Re-initialize from the bridge: while it is valid, the new window starts from the
  // IMU-propagated states (velocity, gravity direction, biases) instead of a fresh
  // visual-inertial initialization, features are triangulated from those poses, and the first
  // solve holds the oldest frame's velocity to the bridge (1 sigma: bridge_velocity_sigma_mps
  // plus bridge_velocity_sigma_growth per second of bridge age), so the scale carries over.
  // Falls back to the visual-inertial initializer (aligned to the bridge in yaw and position)
  // when fewer than min_features_for_outlier_check features triangulate.
  bool reinit_from_bridge = true;
  double bridge_velocity_sigma_mps = 0.05;
  double bridge_velocity_sigma_growth = 0.1;  // m/s per s of dead reckoning

  // IMU input checks (SlidingWindowEstimator::ProcessImu; docs/reliability.md). A sample with a
  // non-finite value or a stamp not after the previous one is dropped and counted
  // (ImuInputStats), never used. A longer interval than max_imu_gap_s between samples is
  // counted as a gap; preintegration interpolates across it, which misses the motion in the gap
  // by far more than the noise densities say, so the IMU factor of a frame interval with a gap
  // has its motion part down-weighted by imu_gap_weight (a factor on the squared whitened
  // position, rotation and velocity residual; the bias random walk keeps its weight): vision
  // carries those frames, and the jump checks of failure detection skip them. Readings at or beyond a
  // configured range (0: unknown) are counted as saturated and used as measured.
  double max_imu_gap_s = 0.05;
  double imu_gap_weight = 1e-4;
  double acc_range_mps2 = 0.0;
  double gyr_range_radps = 0.0;
  // IMU consistency monitor (a diagnostic; it changes no estimate): after each solve, the mean
  // whitened squared residual of the window's IMU factors (intervals with a gap left out) is
  // compared with this run's own level, the median of the last 200 frames (from 50 frames after
  // each initialization on). Above imu_inconsistency_ratio times that (and above 1) for
  // imu_inconsistency_frames frames in a row, the frame output says so once
  // (EstimatorFrameOutput::imu_inconsistent): IMU and vision disagree far more than before, as
  // after a step in a bias. A relative test, because the level itself depends on the sensor and
  // on how right its noise densities are. 0 turns it off.
  double imu_inconsistency_ratio = 20.0;
  int imu_inconsistency_frames = 10;

  // Monocular depth priors (MDI, r_D, r_O): all off = the baseline. Depth maps reach the
  // estimator through SlidingWindowEstimator::AddDepthMap.
  depth::DepthPriorOptions depth;

  void Validate() const;  // throws std::invalid_argument naming the field
};

}  // namespace mdevio::backend
