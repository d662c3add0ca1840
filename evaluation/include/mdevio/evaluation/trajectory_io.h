#pragma once
// Reading and writing trajectories: TUM, KITTI odometry poses, EuRoC ground-truth csv.
//
// Every reader throws FileFormatError whose message names file, line and field, e.g.
//   "est.txt:12: field 'qw' (column 8): 'abc' is not a number".
// Checked: the file opens, column count, numeric and finite fields, strictly increasing
// timestamps, unit quaternions (|q| within 1e-2 of 1: a wrong column order or a non-quaternion
// usually breaks this) and proper rotation matrices (KITTI).

#include <stdexcept>
#include <string>

#include "mdevio/evaluation/trajectory.h"

namespace mdevio {
namespace evaluation {

class FileFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class TrajectoryFormat { kTum, kKitti, kEuroc };

// "tum", "kitti", "euroc" -> format; throws std::invalid_argument otherwise.
TrajectoryFormat ParseTrajectoryFormat(const std::string& name);

// TUM: "t tx ty tz qx qy qz qw" per line, whitespace (or comma) separated, t in seconds.
// Lines that are empty or start with '#' are skipped.
Trajectory ReadTum(const std::string& path);

// KITTI odometry: 12 numbers per line, the row-major 3x4 matrix [R | t] of T_w_c.
// There are no timestamps: pose k gets t_s = k, so two KITTI files associate by index.
// Rotations are projected to the nearest rotation (files print ~9 digits); rows further than
// 1e-2 (Frobenius) from a rotation are rejected.
Trajectory ReadKitti(const std::string& path);

// EuRoC mav0/state_groundtruth_estimate0/data.csv: "#timestamp [ns], p_x, p_y, p_z, q_w, q_x,
// q_y, q_z, ..." comma separated; note q is w first. At least 8 columns; further columns
// (velocity, biases) are ignored. The int64 ns stamp becomes t_s = ns * 1e-9.
Trajectory ReadEurocGroundTruth(const std::string& path);

Trajectory ReadTrajectory(const std::string& path, TrajectoryFormat format);

// Writes TUM with 9 decimals for time and position and 9 for the quaternion. Throws
// std::runtime_error naming the file if it cannot be written.
void WriteTum(const std::string& path, const Trajectory& trajectory);

}  // namespace evaluation
}  // namespace mdevio
