#pragma once
// The frontend's output for one image: what the smoother sees.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace mdevio {

struct TrackedFeature {
  std::int64_t id = -1;  // persistent over the track, unique per tracker, increasing
  int track_length = 0;  // frames this feature has been seen in, this one included (1 = new)
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // (u, v) in the distorted image, px
  // Undistorted point on the normalized plane z = 1 of this camera: (x, y, 1).
  Eigen::Vector3d normalized_point = Eigen::Vector3d::UnitZ();
  // Velocities against the previous frame (zero for new features), for time-offset estimation.
  Eigen::Vector2d pixel_velocity = Eigen::Vector2d::Zero();       // px/s
  Eigen::Vector2d normalized_velocity = Eigen::Vector2d::Zero();  // normalized-plane units/s
  // The depth map's value at the feature, sampled robustly (see DepthSampling), in the map's own
  // kind (inverse or metric, KltTrackerOptions::depth_kind). NaN when no map was given for this
  // frame or the patch had too few valid pixels.
  float depth_value = 0.0f;
};

struct FeatureFrame {
  std::int64_t t_ns = 0;          // image timestamp, ns
  bool has_depth = false;         // a depth map was given for this frame (depth_value sampled)
  std::vector<TrackedFeature> features;
};

}  // namespace mdevio
