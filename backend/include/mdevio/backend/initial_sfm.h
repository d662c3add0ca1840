// Vision-only structure from motion over the initialization window.
//
// Given normalized (undistorted, z = 1) feature observations in N frames and a
// reference frame l that has enough parallax with the newest frame:
//   1. relative pose l -> newest by the five-point method (RANSAC), baseline
//      fixed to 1 (the SfM scale is arbitrary; alignment finds the metric one);
//   2. linear (DLT) triangulation of the features seen by posed frames;
//   3. PnP for every other frame (l+1 .. newest-1, then l-1 .. 0), each time
//      triangulating what the new frame adds;
//   4. a full bundle adjustment (Ceres, poses on mdevio::PoseManifold,
//      reference frame fixed, Huber loss), after which the scale is reset so
//      that |p_l_newest| = 1 again, and points still reprojecting worse than
//      max_triangulation_error_px in some frame are dropped.
// Output poses are CAMERA poses in the reference camera frame l: T_l_ci.
//
// Failure is reported in SfmResult (never thrown) when the geometry does not
// support a solution: too few inliers, pure rotation, PnP without enough
// points, a bundle adjustment that does not fit. Programming errors (an index
// out of range) throw std::invalid_argument.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/backend/initializer_options.h"

namespace mdevio::backend {

// feature id -> normalized point (x, y, 1) in that frame's camera.
using FeatureObservations = std::map<int64_t, Eigen::Vector3d>;

struct RelativePoseResult {
  bool success = false;
  std::string failure_reason;
  Eigen::Isometry3d T_i_j = Eigen::Isometry3d::Identity();  // camera j in camera i, |t| = 1
  int num_inliers = 0;
  double rotation_compensated_parallax_px = 0;
};

struct SfmResult {
  bool success = false;
  std::string failure_reason;
  int reference_frame = -1;                   // l
  std::vector<Eigen::Isometry3d> T_l_c;       // camera pose of every frame in camera l
  std::map<int64_t, Eigen::Vector3d> points_l;  // triangulated features, camera-l frame
  double ba_rms_px = 0;                       // after bundle adjustment (at focal_length_px)
  int num_rejected_points = 0;  // dropped after BA: an observation off by > max_triangulation_error_px
  int ba_iterations = 0;
};

// Mean displacement |x_i - x_j| * focal over the features common to a and b, and
// their number. Returns 0 parallax when nothing is shared.
double AverageParallaxPx(const FeatureObservations& a, const FeatureObservations& b,
                         double focal_length_px, int* num_common);

// Five-point relative pose between two frames (cv::findEssentialMat + recoverPose).
RelativePoseResult EstimateRelativePose(const FeatureObservations& frame_i,
                                        const FeatureObservations& frame_j,
                                        const InitializerOptions& options);

// Linear multi-view triangulation (DLT, SVD) of one point from observations
// (x, y, 1) in cameras with poses T_c_w (world -> camera). Returns false if fewer
// than two observations or the solution is at infinity.
bool TriangulateDlt(const std::vector<Eigen::Isometry3d>& T_c_w,
                    const std::vector<Eigen::Vector3d>& observations, Eigen::Vector3d* p_w);

class InitialSfm {
 public:
  explicit InitialSfm(const InitializerOptions& options);

  // frames: observations per frame; reference_frame: l, with the newest frame
  // (frames.size() - 1) as its partner. T_l_newest: the five-point result.
  SfmResult Solve(const std::vector<FeatureObservations>& frames, int reference_frame,
                  const Eigen::Isometry3d& T_l_newest) const;

 private:
  InitializerOptions options_;
};

}  // namespace mdevio::backend
