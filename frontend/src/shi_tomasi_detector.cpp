#include "mdevio/frontend/shi_tomasi_detector.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace mdevio {

ShiTomasiDetector::ShiTomasiDetector(const ShiTomasiOptions& options) : options_(options) {
  if (options_.block_size < 3 || options_.block_size % 2 == 0) {
    throw std::invalid_argument("ShiTomasiOptions: field 'block_size' must be odd and >= 3");
  }
}

void ShiTomasiDetector::Detect(const cv::Mat& image, const cv::Mat& mask, int max_corners,
                               std::vector<cv::Point2f>* corners) {
  corners->clear();
  if (max_corners <= 0 || image.rows < 3 || image.cols < 3) return;
  CV_Assert(image.type() == CV_8UC1);
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == image.size()));

  // Structure tensor, summed over the block (box filter, unnormalized).
  cv::Sobel(image, dx_, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  cv::Sobel(image, dy_, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  cv::multiply(dx_, dx_, dxx_);
  cv::multiply(dx_, dy_, dxy_);
  cv::multiply(dy_, dy_, dyy_);
  const cv::Size block(options_.block_size, options_.block_size);
  cv::boxFilter(dxx_, sxx_, CV_32F, block, cv::Point(-1, -1), false, cv::BORDER_REFLECT_101);
  cv::boxFilter(dxy_, sxy_, CV_32F, block, cv::Point(-1, -1), false, cv::BORDER_REFLECT_101);
  cv::boxFilter(dyy_, syy_, CV_32F, block, cv::Point(-1, -1), false, cv::BORDER_REFLECT_101);

  // Smaller eigenvalue of [[a, b], [b, c]].
  eig_.create(image.size(), CV_32F);
  float max_value = 0.0f;
  for (int y = 0; y < image.rows; ++y) {
    const float* a = sxx_.ptr<float>(y);
    const float* b = sxy_.ptr<float>(y);
    const float* c = syy_.ptr<float>(y);
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
    float* e = eig_.ptr<float>(y);
    for (int x = 0; x < image.cols; ++x) {
      const float h = 0.5f * (a[x] - c[x]);
      const float v = 0.5f * (a[x] + c[x]) - std::sqrt(h * h + b[x] * b[x]);
      e[x] = v;
      if ((m == nullptr || m[x]) && v > max_value) max_value = v;
    }
  }
  if (!(max_value > 0.0f)) return;
  const float threshold = static_cast<float>(options_.quality * max_value);

  // Local maxima above the threshold, inside the mask and off the one-pixel border.
  cv::dilate(eig_, dilated_, cv::Mat());
  candidates_.clear();
  for (int y = 1; y < image.rows - 1; ++y) {
    const float* e = eig_.ptr<float>(y);
    const float* d = dilated_.ptr<float>(y);
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
    for (int x = 1; x < image.cols - 1; ++x) {
      if (e[x] > threshold && e[x] == d[x] && (m == nullptr || m[x])) {
        candidates_.push_back({e[x], y * image.cols + x});
      }
    }
  }
  // Strongest first; ties in raster order, so the result does not depend on the sort.
  std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& p, const Candidate& q) {
    return p.value != q.value ? p.value > q.value : p.index < q.index;
  });

  // Greedy min-distance selection on a grid of min_distance cells.
  const double min_d = options_.min_distance_px;
  if (min_d < 1.0) {
    for (const Candidate& c : candidates_) {
      if (static_cast<int>(corners->size()) >= max_corners) break;
      corners->emplace_back(static_cast<float>(c.index % image.cols), static_cast<float>(c.index / image.cols));
    }
    return;
  }
  const int cell = std::max(1, static_cast<int>(std::lround(min_d)));
  const int gw = (image.cols + cell - 1) / cell, gh = (image.rows + cell - 1) / cell;
  cell_head_.assign(static_cast<std::size_t>(gw) * gh, -1);
  next_in_cell_.clear();
  const double min_d2 = min_d * min_d;
  for (const Candidate& c : candidates_) {
    if (static_cast<int>(corners->size()) >= max_corners) break;
    const int x = c.index % image.cols, y = c.index / image.cols;
    const int gx = x / cell, gy = y / cell;
    bool ok = true;
    for (int yy = std::max(gy - 1, 0); ok && yy <= std::min(gy + 1, gh - 1); ++yy) {
      for (int xx = std::max(gx - 1, 0); ok && xx <= std::min(gx + 1, gw - 1); ++xx) {
        for (int k = cell_head_[yy * gw + xx]; k >= 0; k = next_in_cell_[k]) {
          const double ddx = x - (*corners)[k].x, ddy = y - (*corners)[k].y;
          if (ddx * ddx + ddy * ddy < min_d2) {
            ok = false;
            break;
          }
        }
      }
    }
    if (!ok) continue;
    const int k = static_cast<int>(corners->size());
    corners->emplace_back(static_cast<float>(x), static_cast<float>(y));
    next_in_cell_.push_back(cell_head_[gy * gw + gx]);
    cell_head_[gy * gw + gx] = k;
  }
}

}  // namespace mdevio
