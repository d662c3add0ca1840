// Private to the estimator's sources: one window frame, shared by sliding_window_estimator.cpp
// (problem, solve, marginalization) and sliding_window_depth.cpp (the depth priors).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "mdevio/backend/sliding_window_estimator.h"

namespace mdevio::backend {

struct SlidingWindowEstimator::Frame {
  int64_t id = 0;
  int64_t t_ns = 0;        // IMU clock
  int64_t image_t_ns = 0;  // the FeatureFrame's stamp (depth maps are matched by it)
  bool has_map = false;    // a depth map was sampled into its observations
  // Per-frame affine alignment of that map (AffineAlignmentOptions::per_frame).
  bool align_tried = false, aligned = false;
  double align_s = 0.0, align_t = 0.0;
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};
  double speed_bias[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  // From the previous window frame to this one: raw samples (for merging) and the integral.
  std::vector<ImuSample> imu_samples;
  std::shared_ptr<ImuPreintegration> imu;
  bool in_problem = false;
  std::optional<ImuState> bridged;  // the bridge state at t_ns, while one is active
};

}  // namespace mdevio::backend
