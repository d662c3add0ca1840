#pragma once
// Outlier rejection of two-view correspondences with a RANSAC fundamental matrix, on undistorted
// points (as VINS-Mono's rejectWithF): the normalized points are mapped to a virtual pinhole
// camera of focal length virtual_focal_px, so that threshold_px means the same for every lens.

#include <vector>

#include <opencv2/core.hpp>

namespace mdevio {

enum class FundamentalMethod {
  kRansac,        // cv::FM_RANSAC, as VINS-Mono: ~80 us for 150 points, but its unrefined model
                  // drops 2-17% of true inliers at 1 px (tests/frontend/test_fundamental_rejection)
  kUsacAccurate,  // cv::USAC_ACCURATE (local optimization): ~240 us; with confidence 0.999 it kept
                  // all inliers in the same test (at 0.99 one trial of five lost 7.5%)
};

struct FundamentalRansacOptions {
  FundamentalMethod method = FundamentalMethod::kRansac;
  double threshold_px = 1.0;        // max distance to the epipolar line, virtual-camera px
  double confidence = 0.99;         // RANSAC confidence
  double virtual_focal_px = 460.0;  // VINS-Mono's FOCAL_LENGTH

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

// xy_prev[i] <-> xy_cur[i] are points on the normalized planes (z = 1) of two frames. Sets
// (*inlier)[i] = 1 for correspondences consistent with the estimated epipolar geometry, 0 for the
// rest, and returns the number of inliers. With fewer than 8 correspondences it rejects nothing
// (too few for a fundamental matrix). `scratch_prev/cur` are reused buffers (no allocation when
// their capacity suffices); the sizes of xy_prev and xy_cur must match (else
// std::invalid_argument).
int RejectWithFundamental(const std::vector<cv::Point2d>& xy_prev,
                          const std::vector<cv::Point2d>& xy_cur,
                          const FundamentalRansacOptions& options, std::vector<unsigned char>* inlier,
                          std::vector<cv::Point2f>* scratch_prev, std::vector<cv::Point2f>* scratch_cur);

}  // namespace mdevio
