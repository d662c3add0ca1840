#pragma once
// Robust reading of a depth map at a feature. Network maps are noisy and bleed across depth
// edges, so a single pixel is a poor sample.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "mdevio/frontend/depth_map.h"

namespace mdevio {

enum class DepthSampling {
  kNone,           // do not sample
  kMedian3x3,      // median of the valid pixels of the 3x3 patch; NaN if fewer than half valid
  kMaxInverse5x5,  // nearest valid pixel of the 5x5 patch (max inverse depth; the paper's MDI
                   // choice, which favours the foreground at depth edges); NaN if none valid
};

// Samples `depth` (CV_32FC1, of kind `kind`) at `pixel`, a position in an image of size
// image_size; the map may have another resolution (coordinates are scaled, pixel centres kept).
// Returns the value in the map's own kind, or NaN. Never reads outside the map.
float SampleDepth(const cv::Mat& depth, DepthKind kind, DepthSampling mode,
                  const Eigen::Vector2d& pixel, const cv::Size& image_size);

}  // namespace mdevio
