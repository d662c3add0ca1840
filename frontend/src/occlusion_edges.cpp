#include "mdevio/frontend/occlusion_edges.h"

#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace mdevio {

void OcclusionEdgeOptions::Validate() const {
  if (!(ratio >= 0.0 && ratio <= 10.0)) {
    throw std::invalid_argument("OcclusionEdgeOptions: field 'ratio' must be in [0, 10], got " +
                                std::to_string(ratio));
  }
  if (radius_px < 1 || radius_px > 20) {
    throw std::invalid_argument("OcclusionEdgeOptions: field 'radius_px' must be in [1, 20], got " +
                                std::to_string(radius_px));
  }
}

OcclusionEdgeMasker::OcclusionEdgeMasker(const OcclusionEdgeOptions& options) : options_(options) {
  options_.Validate();
}

void OcclusionEdgeMasker::Compute(const cv::Mat& depth, DepthKind kind, const cv::Size& image_size,
                                  cv::Mat* mask) {
  CheckDepthMap(depth, image_size, "OcclusionEdgeMasker::Compute");
  inv_.create(depth.size(), CV_32FC1);
  for (int v = 0; v < depth.rows; ++v) {
    const float* in = depth.ptr<float>(v);
    float* out = inv_.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const float q = IsValidDepth(in[u]) ? (kind == DepthKind::kInverse ? in[u] : 1.0f / in[u])
                                          : 0.0f;
      out[u] = IsValidDepth(q) ? q : 0.0f;
    }
  }
  const int k = 2 * options_.radius_px + 1;
  const cv::Mat box = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k));
  cv::dilate(inv_, max_, box, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::erode(inv_, min_, box, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  // Edge where max > (1 + ratio) min (min 0: any max > 0); 255 where eligible.
  const float f = static_cast<float>(1.0 + options_.ratio);
  edges_.create(depth.size(), CV_8UC1);
  for (int v = 0; v < depth.rows; ++v) {
    const float* hi = max_.ptr<float>(v);
    const float* lo = min_.ptr<float>(v);
    unsigned char* out = edges_.ptr<unsigned char>(v);
    for (int u = 0; u < depth.cols; ++u) out[u] = hi[u] > f * lo[u] ? 0 : 255;
  }
  if (edges_.size() == image_size) {
    edges_.copyTo(*mask);
  } else {
    cv::resize(edges_, *mask, image_size, 0.0, 0.0, cv::INTER_NEAREST);
  }
}

}  // namespace mdevio
