#pragma once
// What a depth map handed to the frontend holds. Maps are CV_32FC1; pixels that are NaN, Inf or
// <= 0 are invalid (no prediction) and are ignored wherever the frontend reads a map.

#include <limits>

#include <opencv2/core.hpp>

namespace mdevio {

enum class DepthKind {
  kInverse,  // inverse depth (the depth networks' native output; 0 = infinitely far)
  kMetric,   // metric depth, m (or any positive multiple of it)
};

inline bool IsValidDepth(float v) { return v > 0.0f && v < std::numeric_limits<float>::infinity(); }

// Throws std::invalid_argument, prefixed by `who`, unless depth is a non-empty CV_32FC1 map whose
// aspect ratio is within 5% of image_size's (maps of another resolution are accepted: the
// frontend rescales coordinates). An empty map is not checked here: it means "no map".
void CheckDepthMap(const cv::Mat& depth, const cv::Size& image_size, const char* who);

}  // namespace mdevio
