// Observations of every feature across the frames of the sliding window, keyed
// by feature id and frame id (frame ids are the estimator's, unique and
// increasing; they never change when the window slides).
//
// A feature's anchor is its first observation in the window; its depth is the
// inverse depth lambda = 1 / z in the anchor CAMERA frame (the estimator's
// parameter block lives here, so its address is stable: features sit in a
// std::map whose nodes never move).
//
// Thread safety: none; one owner.
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/problem.h>

#include "mdevio/backend/estimator_options.h"

namespace mdevio::backend {

struct FeatureObservation {
  int64_t frame_id = 0;
  Eigen::Vector3d point = Eigen::Vector3d::UnitZ();  // normalized (x, y, 1) in that camera
  ceres::ResidualBlockId residual = nullptr;          // set by the estimator, null if none
  // For time-offset estimation (reprojection_td_factor.h): the point's image velocity
  // (normalized units per second) and the offset estimate in use when it was stored.
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double td_meas = 0.0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // distorted image position, px
  // The depth network's inverse depth at the feature in this frame (relative: up to an affine
  // map; 1/z for metric maps), NaN until the frame's map arrives (depth_prior_options.h):
  // mde from the 3x3 median (depth residuals, alignment, ordinal pairs), mde_max the largest
  // in the 5x5 patch (MDI: favours the foreground at depth edges).
  double mde = std::numeric_limits<double>::quiet_NaN();
  double mde_max = std::numeric_limits<double>::quiet_NaN();
};

// One observation handed to AddFrame().
struct NewObservation {
  Eigen::Vector3d point = Eigen::Vector3d::UnitZ();    // normalized (x, y, 1)
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // normalized units per second
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();     // px (for sampling depth maps)
};

struct Feature {
  int64_t id = -1;
  std::vector<FeatureObservation> observations;  // in frame order; front() is the anchor
  double inv_depth[1] = {0.0};                   // the Ceres block (1 / z in the anchor camera)
  bool has_depth = false;
  bool in_problem = false;  // inv_depth is a parameter block of the estimator's problem
  bool depth_from_mde = false;  // the depth came from the network (MDI), not triangulation
  ceres::ResidualBlockId depth_residual = nullptr;  // r_D in the problem, if any

  int64_t anchor_frame() const { return observations.front().frame_id; }
  const FeatureObservation* Find(int64_t frame_id) const;
};

// What AddFrame() decided about the frame before the new one.
struct KeyframeDecision {
  bool second_newest_is_keyframe = true;
  double average_parallax_px = 0.0;  // between the 3rd and 2nd newest frames
  int tracked = 0;                   // features of the new frame seen before
};

using CameraPoses = std::unordered_map<int64_t, Eigen::Isometry3d>;  // frame id -> T_w_c

class FeatureManager {
 public:
  explicit FeatureManager(const FeatureManagerOptions& options);

  // Appends a frame (id larger than every previous one) with its observations
  // (feature id -> normalized point) and applies VINS-Mono's keyframe rule.
  // td_meas is stored with every observation (the time offset the frame's time used).
  KeyframeDecision AddFrame(int64_t frame_id, const std::map<int64_t, NewObservation>& observations,
                            double td_meas = 0.0);
  // Points only (zero velocity).
  KeyframeDecision AddFrame(int64_t frame_id, const std::map<int64_t, Eigen::Vector3d>& points);

  // Linear (DLT) triangulation, in the anchor camera, of every feature without
  // depth that has enough observations with poses and enough ray angle.
  // Returns the number of features that got a depth.
  int Triangulate(const CameraPoses& T_w_c);

  // Removes a frame's observations. Features anchored there get their depth
  // moved to the new anchor (using T_w_c of both frames, when known) and are
  // marked !in_problem; features left without observations are erased.
  // The caller must have removed the corresponding residuals first.
  void RemoveFrame(int64_t frame_id, const CameraPoses& T_w_c);

  // Mean reprojection error (px) of a feature with depth over its non-anchor
  // observations; negative when it cannot be computed (behind a camera).
  double MeanReprojectionErrorPx(const Feature& f, const CameraPoses& T_w_c) const;

  // Removes one feature entirely (caller removed its block first).
  void Erase(int64_t feature_id) { features_.erase(feature_id); }
  void Clear();

  std::map<int64_t, Feature>& features() { return features_; }
  const std::map<int64_t, Feature>& features() const { return features_; }
  const std::deque<int64_t>& frames() const { return frames_; }

 private:
  FeatureManagerOptions options_;
  std::map<int64_t, Feature> features_;
  std::deque<int64_t> frames_;  // window frame ids, oldest first
};

}  // namespace mdevio::backend
