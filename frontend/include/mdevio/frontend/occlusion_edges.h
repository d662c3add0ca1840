#pragma once
// Occlusion edges of a depth map, where new corners should not be taken (not in the paper).
//
// A corner on an occlusion boundary is not a point in the world: its patch holds the foreground
// edge over a background that slides behind it, so KLT follows neither surface. On a textured
// image the detector rarely picks such places, but DIFT's composition puts a strong depth edge
// there, and the corner score loves it (measured on rich_handheld: Inverse DIFT with exact,
// error-free maps still raised the ATE, docs/frontend.md). Creases (a wall meeting the floor)
// keep their inverse depth continuous and stay eligible, which is where DIFT's gradient helps.
//
// A pixel is an occlusion edge when, over the (2 radius + 1)^2 window around it, the largest
// inverse depth exceeds (1 + ratio) times the smallest. Invalid pixels (no prediction, sky)
// count as inverse depth 0 (infinitely far), so the rim of the sky and of holes is an edge too.

#include <opencv2/core.hpp>

#include "mdevio/frontend/depth_map.h"

namespace mdevio {

struct OcclusionEdgeOptions {
  double ratio = 0.0;  // > 0 enables; e.g. 0.2: a 20 % jump in (inverse) depth is an edge
  int radius_px = 3;   // window half-side, in the map's pixels
  void Validate() const;  // throws std::invalid_argument naming the field
};

// depth (CV_32FC1 of `kind`, any resolution of the image's aspect ratio) -> mask (CV_8UC1,
// image_size): 0 on occlusion edges, 255 elsewhere. Scratch buffers are the caller's to reuse.
class OcclusionEdgeMasker {
 public:
  explicit OcclusionEdgeMasker(const OcclusionEdgeOptions& options);  // validates
  void Compute(const cv::Mat& depth, DepthKind kind, const cv::Size& image_size, cv::Mat* mask);

 private:
  OcclusionEdgeOptions options_;
  cv::Mat inv_, max_, min_, edges_;
};

}  // namespace mdevio
