#include "mdevio/frontend/depth_sampling.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mdevio {

float SampleDepth(const cv::Mat& depth, DepthKind kind, DepthSampling mode,
                  const Eigen::Vector2d& pixel, const cv::Size& image_size) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (mode == DepthSampling::kNone || depth.empty() || !pixel.allFinite()) return nan;
  // Pixel centres map to pixel centres: (u + 0.5) * scale - 0.5.
  const double su = static_cast<double>(depth.cols) / image_size.width;
  const double sv = static_cast<double>(depth.rows) / image_size.height;
  const int cu = static_cast<int>(std::lround((pixel.x() + 0.5) * su - 0.5));
  const int cv_ = static_cast<int>(std::lround((pixel.y() + 0.5) * sv - 0.5));
  const int half = mode == DepthSampling::kMedian3x3 ? 1 : 2;
  const int u0 = std::max(cu - half, 0), u1 = std::min(cu + half, depth.cols - 1);
  const int v0 = std::max(cv_ - half, 0), v1 = std::min(cv_ + half, depth.rows - 1);
  if (u0 > u1 || v0 > v1) return nan;

  float values[25];
  int n_valid = 0;
  for (int v = v0; v <= v1; ++v) {
    const float* row = depth.ptr<float>(v);
    for (int u = u0; u <= u1; ++u) {
      if (IsValidDepth(row[u])) values[n_valid++] = row[u];
    }
  }
  const int n_inside = (u1 - u0 + 1) * (v1 - v0 + 1);
  if (mode == DepthSampling::kMedian3x3) {
    if (2 * n_valid < n_inside || n_valid == 0) return nan;
    std::sort(values, values + n_valid);
    return n_valid % 2 == 1 ? values[n_valid / 2]
                            : 0.5f * (values[n_valid / 2 - 1] + values[n_valid / 2]);
  }
  if (n_valid == 0) return nan;
  // Nearest point: largest inverse depth, or smallest metric depth.
  return kind == DepthKind::kInverse ? *std::max_element(values, values + n_valid)
                                     : *std::min_element(values, values + n_valid);
}

}  // namespace mdevio
