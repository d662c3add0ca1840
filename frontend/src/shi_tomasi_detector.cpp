#include "mdevio/frontend/shi_tomasi_detector.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace mdevio {

ShiTomasiDetector::ShiTomasiDetector(const ShiTomasiOptions& options) : options_(options) {
  auto fail = [](const char* field, double v, const char* what) {
    throw std::invalid_argument(std::string("ShiTomasiOptions: field '") + field + "' " + what +
                                ", got " + std::to_string(v));
  };
  if (options_.block_size < 3 || options_.block_size % 2 == 0) {
    fail("block_size", options_.block_size, "must be odd and >= 3");
  }
  if (!(options_.quality > 0.0 && options_.quality < 1.0)) {
    fail("quality", options_.quality, "must be in (0, 1)");
  }
  if (!(options_.min_distance_px >= 0.0)) fail("min_distance_px", options_.min_distance_px, "must be >= 0");
  if (!(options_.min_eigenvalue >= 0.0 && std::isfinite(options_.min_eigenvalue))) {
    fail("min_eigenvalue", options_.min_eigenvalue, "must be finite and >= 0");
  }
}

void ShiTomasiDetector::Response(const cv::Mat& image, cv::Mat* eig) {
  cv::Sobel(image, dx_, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  cv::Sobel(image, dy_, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  const int rows = image.rows, cols = image.cols, h = options_.block_size / 2;
  const std::size_t padded = static_cast<std::size_t>(cols + 2 * h);
  va_.resize(padded);
  vb_.resize(padded);
  vc_.resize(padded);
  float* const A = va_.data() + h;
  float* const B = vb_.data() + h;
  float* const C = vc_.data() + h;
  eig->create(image.size(), CV_32F);
  for (int y = 0; y < rows; ++y) {
    // Column sums of the tensor's entries over the block's rows (border: reflect 101, as
    // cv::boxFilter's default in goodFeaturesToTrack).
    for (int k = 0; k < 2 * h + 1; ++k) {
      const int r = cv::borderInterpolate(y - h + k, rows, cv::BORDER_REFLECT_101);
      const float* gx = dx_.ptr<float>(r);
      const float* gy = dy_.ptr<float>(r);
      if (k == 0) {
        for (int x = 0; x < cols; ++x) {
          A[x] = gx[x] * gx[x];
          B[x] = gx[x] * gy[x];
          C[x] = gy[x] * gy[x];
        }
      } else {
        for (int x = 0; x < cols; ++x) {
          A[x] += gx[x] * gx[x];
          B[x] += gx[x] * gy[x];
          C[x] += gy[x] * gy[x];
        }
      }
    }
    for (int i = 1; i <= h; ++i) {
      const int l = cv::borderInterpolate(-i, cols, cv::BORDER_REFLECT_101);
      const int r = cv::borderInterpolate(cols - 1 + i, cols, cv::BORDER_REFLECT_101);
      A[-i] = A[l], B[-i] = B[l], C[-i] = C[l];
      A[cols - 1 + i] = A[r], B[cols - 1 + i] = B[r], C[cols - 1 + i] = C[r];
    }
    // Row sums of the column sums, then the smaller eigenvalue of [[a, b], [b, c]].
    float* e = eig->ptr<float>(y);
    if (h == 1) {
      for (int x = 0; x < cols; ++x) {
        const float a = A[x - 1] + A[x] + A[x + 1];
        const float b = B[x - 1] + B[x] + B[x + 1];
        const float c = C[x - 1] + C[x] + C[x + 1];
        const float d = 0.5f * (a - c);
        e[x] = 0.5f * (a + c) - std::sqrt(d * d + b * b);
      }
    } else {
      for (int x = 0; x < cols; ++x) {
        float a = 0.0f, b = 0.0f, c = 0.0f;
        for (int j = -h; j <= h; ++j) {
          a += A[x + j];
          b += B[x + j];
          c += C[x + j];
        }
        const float d = 0.5f * (a - c);
        e[x] = 0.5f * (a + c) - std::sqrt(d * d + b * b);
      }
    }
  }
}

namespace {

// The response of Response() at one pixel, for the few candidates a floor image is checked at:
// the same reflect-101 borders, and the same value (the tensor's entries are integers below
// 2^24, so float sums are exact in any order).
float PointResponse(const cv::Mat& image, int x, int y, int h) {
  if (x - h - 1 >= 0 && y - h - 1 >= 0 && x + h + 1 < image.cols && y + h + 1 < image.rows) {
    // Interior: no border, so read rows directly. Same gradients (small integers, exact) summed
    // in the same order as the general path below, so the same float. This is the hot path on
    // low texture, where every one of thousands of noise maxima is checked (callgrind: the
    // general path with its cv::borderInterpolate calls was over half of the tracker's
    // instructions on lowtex_corridor).
    if (h == 1) {
      // 3x3 block: |entries| <= 9 * 1020^2 < 2^24, so the float sums below are exact and equal
      // these integer sums.
      int ia = 0, ib = 0, ic = 0;
      for (int j = -1; j <= 1; ++j) {
        const unsigned char* r0 = image.ptr<unsigned char>(y + j - 1) + x;
        const unsigned char* r1 = image.ptr<unsigned char>(y + j) + x;
        const unsigned char* r2 = image.ptr<unsigned char>(y + j + 1) + x;
        for (int i = -1; i <= 1; ++i) {
          const int gx = (r0[i + 1] - r0[i - 1]) + 2 * (r1[i + 1] - r1[i - 1]) + (r2[i + 1] - r2[i - 1]);
          const int gy = (r2[i - 1] - r0[i - 1]) + 2 * (r2[i] - r0[i]) + (r2[i + 1] - r0[i + 1]);
          ia += gx * gx;
          ib += gx * gy;
          ic += gy * gy;
        }
      }
      const float a = static_cast<float>(ia), b = static_cast<float>(ib), c = static_cast<float>(ic);
      const float d = 0.5f * (a - c);
      return 0.5f * (a + c) - std::sqrt(d * d + b * b);
    }
    float a = 0.0f, b = 0.0f, c = 0.0f;
    for (int j = -h; j <= h; ++j) {
      const unsigned char* r0 = image.ptr<unsigned char>(y + j - 1) + x;
      const unsigned char* r1 = image.ptr<unsigned char>(y + j) + x;
      const unsigned char* r2 = image.ptr<unsigned char>(y + j + 1) + x;
      for (int i = -h; i <= h; ++i) {
        const float gx = (static_cast<float>(r0[i + 1]) - static_cast<float>(r0[i - 1])) +
                         2.0f * (static_cast<float>(r1[i + 1]) - static_cast<float>(r1[i - 1])) +
                         (static_cast<float>(r2[i + 1]) - static_cast<float>(r2[i - 1]));
        const float gy = (static_cast<float>(r2[i - 1]) - static_cast<float>(r0[i - 1])) +
                         2.0f * (static_cast<float>(r2[i]) - static_cast<float>(r0[i])) +
                         (static_cast<float>(r2[i + 1]) - static_cast<float>(r0[i + 1]));
        a += gx * gx;
        b += gx * gy;
        c += gy * gy;
      }
    }
    const float d = 0.5f * (a - c);
    return 0.5f * (a + c) - std::sqrt(d * d + b * b);
  }
  auto at = [&image](int u, int v) {
    u = cv::borderInterpolate(u, image.cols, cv::BORDER_REFLECT_101);
    v = cv::borderInterpolate(v, image.rows, cv::BORDER_REFLECT_101);
    return static_cast<float>(image.at<unsigned char>(v, u));
  };
  float a = 0.0f, b = 0.0f, c = 0.0f;
  for (int j = -h; j <= h; ++j) {
    const int v = cv::borderInterpolate(y + j, image.rows, cv::BORDER_REFLECT_101);
    for (int i = -h; i <= h; ++i) {
      const int u = cv::borderInterpolate(x + i, image.cols, cv::BORDER_REFLECT_101);
      const float gx = (at(u + 1, v - 1) - at(u - 1, v - 1)) + 2.0f * (at(u + 1, v) - at(u - 1, v)) +
                       (at(u + 1, v + 1) - at(u - 1, v + 1));
      const float gy = (at(u - 1, v + 1) - at(u - 1, v - 1)) + 2.0f * (at(u, v + 1) - at(u, v - 1)) +
                       (at(u + 1, v + 1) - at(u + 1, v - 1));
      a += gx * gx;
      b += gx * gy;
      c += gy * gy;
    }
  }
  const float d = 0.5f * (a - c);
  return 0.5f * (a + c) - std::sqrt(d * d + b * b);
}

}  // namespace

void ShiTomasiDetector::Detect(const cv::Mat& image, const cv::Mat& mask, int max_corners,
                               std::vector<cv::Point2f>* corners) {
  corners->clear();
  if (max_corners <= 0 || image.rows < 3 || image.cols < 3) return;
  CV_Assert(image.type() == CV_8UC1);
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == image.size()));
  Response(image, &eig_);
  Select(eig_, nullptr, mask, max_corners, corners);
}

void ShiTomasiDetector::Detect(const cv::Mat& image, const cv::Mat& floor_image, const cv::Mat& mask,
                               int max_corners, std::vector<cv::Point2f>* corners) {
  corners->clear();
  if (max_corners <= 0 || image.rows < 3 || image.cols < 3) return;
  CV_Assert(image.type() == CV_8UC1);
  CV_Assert(floor_image.type() == CV_8UC1 && floor_image.size() == image.size());
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == image.size()));
  Response(image, &eig_);
  Select(eig_, options_.min_eigenvalue > 0.0 ? &floor_image : nullptr, mask, max_corners, corners);
}

void ShiTomasiDetector::Select(const cv::Mat& eig, const cv::Mat* floor_image, const cv::Mat& mask,
                               int max_corners, std::vector<cv::Point2f>* corners) {
  const int rows = eig.rows, cols = eig.cols;
  // Strongest response in the mask; eight independent lanes so that the loop vectorizes.
  float lanes[8] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  for (int y = 0; y < rows; ++y) {
    const float* e = eig.ptr<float>(y);
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
    int x = 0;
    for (; x + 8 <= cols; x += 8) {
      for (int j = 0; j < 8; ++j) {
        const float v = (m == nullptr || m[x + j]) ? e[x + j] : 0.0f;
        lanes[j] = lanes[j] > v ? lanes[j] : v;
      }
    }
    for (; x < cols; ++x) {
      const float v = (m == nullptr || m[x]) ? e[x] : 0.0f;
      lanes[0] = lanes[0] > v ? lanes[0] : v;
    }
  }
  float max_value = 0.0f;
  for (float v : lanes) max_value = std::max(max_value, v);
  if (!(max_value > 0.0f)) return;
  float threshold = static_cast<float>(options_.quality * max_value);
  // The floor in the response's raw units: Sobel gradients are 8x the grey-level gradient, and
  // the tensor is summed, not averaged, over block_size^2 pixels.
  const float floor_raw = static_cast<float>(options_.min_eigenvalue * 64.0 * options_.block_size *
                                             options_.block_size);
  if (floor_image == nullptr && floor_raw > 0.0f) {
    if (!(max_value >= floor_raw)) return;
    threshold = std::max(threshold, std::nextafter(floor_raw, 0.0f));  // e > threshold <=> e >= floor
  }

  // Local maxima (>= all 8 neighbours: what "equal to the 3x3 dilation" means) above the
  // threshold, inside the mask and off the one-pixel border. Neighbours are only compared for
  // pixels above the threshold, which is why this beats a full-image cv::dilate.
  candidates_.clear();
  for (int y = 1; y < rows - 1; ++y) {
    const float* up = eig.ptr<float>(y - 1);
    const float* e = eig.ptr<float>(y);
    const float* down = eig.ptr<float>(y + 1);
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
    for (int x = 1; x < cols - 1; ++x) {
      const float v = e[x];
      if (!(v > threshold) || (m != nullptr && !m[x])) continue;
      if (v < e[x - 1] || v < e[x + 1] || v < up[x - 1] || v < up[x] || v < up[x + 1] ||
          v < down[x - 1] || v < down[x] || v < down[x + 1]) {
        continue;
      }
      candidates_.push_back({v, y * cols + x});
    }
  }

  // Strongest first, ties in raster order, so the result does not depend on the container. A
  // heap, not a sort: after the first frame only a few corners are wanted out of thousands.
  const auto weaker = [](const Candidate& p, const Candidate& q) {
    return p.value != q.value ? p.value < q.value : p.index > q.index;
  };
  std::make_heap(candidates_.begin(), candidates_.end(), weaker);
  auto heap_end = candidates_.end();
  // The floor on another image is checked only for candidates about to be taken: a few per frame
  // on texture. On low texture the floor rejects most candidates (thousands of noise maxima per
  // frame), so once it has rejected kPrefilterAfter of them, the rest of the heap is filtered in
  // one pass and re-heaped: the same corners in the same order (a rejected candidate changes
  // nothing for the others), without the heap pops and grid checks of the rejected ones.
  const auto floor_at = [&](const Candidate& c) {
    return PointResponse(*floor_image, c.index % cols, c.index / cols, options_.block_size / 2);
  };
  constexpr int kPrefilterAfter = 256;
  int rejected = 0;
  bool filtered = false;
  const auto below_floor = [&](const Candidate& c) {
    if (floor_image == nullptr || filtered) return false;
    if (floor_at(c) >= floor_raw) return false;
    if (++rejected == kPrefilterAfter) {
      heap_end = std::remove_if(candidates_.begin(), heap_end,
                                [&](const Candidate& q) { return !(floor_at(q) >= floor_raw); });
      std::make_heap(candidates_.begin(), heap_end, weaker);
      filtered = true;
    }
    return true;
  };
  auto next = [&]() -> const Candidate& {
    std::pop_heap(candidates_.begin(), heap_end, weaker);
    --heap_end;
    return *heap_end;
  };

  // Greedy min-distance selection on a grid of min_distance cells.
  const double min_d = options_.min_distance_px;
  if (min_d < 1.0) {
    while (heap_end != candidates_.begin() && static_cast<int>(corners->size()) < max_corners) {
      const Candidate& c = next();
      if (below_floor(c)) continue;
      corners->emplace_back(static_cast<float>(c.index % cols), static_cast<float>(c.index / cols));
    }
    return;
  }
  const int cell = std::max(1, static_cast<int>(std::lround(min_d)));
  const int gw = (cols + cell - 1) / cell, gh = (rows + cell - 1) / cell;
  cell_head_.assign(static_cast<std::size_t>(gw) * gh, -1);
  next_in_cell_.clear();
  const double min_d2 = min_d * min_d;
  while (heap_end != candidates_.begin() && static_cast<int>(corners->size()) < max_corners) {
    const Candidate& c = next();
    const int x = c.index % cols, y = c.index / cols;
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
    if (!ok || below_floor(c)) continue;
    const int k = static_cast<int>(corners->size());
    corners->emplace_back(static_cast<float>(x), static_cast<float>(y));
    next_in_cell_.push_back(cell_head_[gy * gw + gx]);
    cell_head_[gy * gw + gx] = k;
  }
}

}  // namespace mdevio
