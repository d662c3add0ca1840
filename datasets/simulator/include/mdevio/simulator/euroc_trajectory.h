// Real MAV motion: a quintic B-spline fitted to a EuRoC ground-truth trajectory
// ("# timestamp(s) tx ty tz qx qy qz qw", 200 Hz), so that the IMU can be simulated from
// exact derivatives. Orientation is fitted as ZYX Euler angles of the vehicle frame
// (R_w_b R_v_b^T with the default mount), which stays far from gimbal lock because the
// EuRoC MAV flies with body x up.
#pragma once

#include <memory>
#include <string>

#include "mdevio/simulator/parametric_trajectory.h"

namespace mdevio::sim {

struct EurocTrajectoryOptions {
  double start_offset_s = 0;  // skip this much of the recording
  double duration_s = 0;      // 0: to the end
  double knot_spacing_s = 0.1;
  double smoothing_weight = 1e-3;  // second-difference penalty on control points
};

struct EurocFitReport {
  int samples = 0;
  double rms_position_m = 0, max_position_m = 0;
  double rms_rotation_deg = 0, max_rotation_deg = 0;
  double max_abs_pitch_deg = 0;  // distance from gimbal lock of the fitted angles
};

// Throws std::runtime_error naming the file and line on malformed input.
std::unique_ptr<ParametricTrajectory> FitEurocTrajectory(const std::string& path,
                                                         const EurocTrajectoryOptions& options,
                                                         EurocFitReport* report = nullptr);

}  // namespace mdevio::sim
