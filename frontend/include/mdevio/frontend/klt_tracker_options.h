#pragma once
// Settings of the KLT tracker. Defaults are VINS-Mono's (config/euroc/euroc_config.yaml and
// feature_tracker): 150 features 30 px apart, 21x21 window over 4 pyramid images, CLAHE on,
// fundamental RANSAC at 1 px on a virtual 460 px camera.

#include <iosfwd>

#include "mdevio/frontend/depth_map.h"
#include "mdevio/frontend/depth_sampling.h"
#include "mdevio/frontend/dift.h"
#include "mdevio/frontend/occlusion_edges.h"
#include "mdevio/frontend/fundamental_rejection.h"

namespace mdevio {

struct KltTrackerOptions {
  // Detection (Shi-Tomasi, as cv::goodFeaturesToTrack; see shi_tomasi_detector.h).
  int max_features = 150;         // VINS-Mono max_cnt
  double min_distance_px = 30.0;  // VINS-Mono min_dist: between any two features after each frame
  double corner_quality = 0.01;   // relative to the best corner's min eigenvalue
  int corner_block_size = 3;      // px
  // Absolute floor on the Shi-Tomasi response, measured on the unequalized image (grey, or the
  // DIFT composition), so that it means the same with or without CLAHE: a new corner's
  // structure tensor, averaged over the block, must have a smaller eigenvalue of at least this,
  // in (grey levels / px)^2 (see ShiTomasiOptions::min_eigenvalue). corner_quality is relative
  // to the strongest corner, so on a blank wall it passes sensor noise, which CLAHE amplifies
  // into corners that die within a frame or two. Default 4: read noise of sigma 2 grey levels
  // alone peaks at ~3 over a whole 752x480 image (sigma 3: ~7); on the simulator suite it lifted
  // blank-wall track length from 3.7 to 18 frames and left rich_handheld unchanged
  // (docs/frontend.md). Raise it for noisier cameras. 0 disables the floor (VINS-Mono).
  double corner_min_eigenvalue = 4.0;
  // Detect new corners on the CLAHE image (true, VINS-Mono) or on the unequalized image (false;
  // LK still tracks on the CLAHE image). Without equalize both are the same image.
  bool detect_on_equalized = true;

  // Tracking (pyramidal Lucas-Kanade, cv::calcOpticalFlowPyrLK).
  int lk_window_px = 21;       // square window side, odd
  int lk_max_level = 3;        // OpenCV maxLevel: pyramid levels 0..3
  int lk_max_iterations = 30;  // per level
  double lk_epsilon = 0.01;    // px, stop when the update is smaller
  // Track back from the new frame and drop features that do not return within
  // backward_max_error_px of where they started (VINS-Fusion's flow_back). Off in VINS-Mono.
  bool backward_check = false;
  double backward_max_error_px = 0.5;
  // Features closer than this to the image edge are dropped (VINS-Mono BORDER_SIZE).
  double border_px = 1.0;

  // Outliers: fundamental-matrix RANSAC on undistorted points.
  bool fundamental_ransac = true;
  FundamentalRansacOptions ransac;

  // Contrast-limited histogram equalization before tracking (VINS-Mono EQUALIZE = 1).
  bool equalize = true;
  double clahe_clip_limit = 3.0;
  int clahe_tile_grid = 8;  // tiles per side

  // Depth maps handed in with a frame: what they hold, and how features sample them.
  DepthKind depth_kind = DepthKind::kInverse;
  DepthSampling depth_sampling = DepthSampling::kMaxInverse5x5;

  // Depth-Injected Feature Tracking; dift.enabled is the one switch.
  DiftOptions dift;
  // With a depth map given: no new corners on its occlusion edges (off at ratio 0).
  OcclusionEdgeOptions occlusion_edges;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

std::ostream& operator<<(std::ostream& os, const KltTrackerOptions& options);

}  // namespace mdevio
