#include "mdevio/simulator/texture.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace mdevio::sim {

Texture::Texture(const cv::Mat& base, TextureWrap wrap) : wrap_(wrap) {
  if (base.empty() || base.type() != CV_32F || base.rows != base.cols ||
      (base.rows & (base.rows - 1)) != 0) {
    throw std::invalid_argument("Texture: base image must be a square CV_32F power-of-two image, got " +
                                std::to_string(base.cols) + "x" + std::to_string(base.rows));
  }
  size_ = base.rows;
  levels_.push_back(base.clone());
  // 2x2 box averaging of a power-of-two image never crosses the border, so the
  // pyramid of a tileable texture stays tileable.
  while (levels_.back().rows > 1) {
    cv::Mat next;
    cv::resize(levels_.back(), next, cv::Size(levels_.back().cols / 2, levels_.back().rows / 2), 0, 0,
               cv::INTER_AREA);
    levels_.push_back(next);
  }
}

float Texture::SampleLevel(int level, double s, double t) const {
  const cv::Mat& img = levels_[static_cast<size_t>(level)];
  const int n = img.rows;
  const float scale = 1.0f / static_cast<float>(1 << level);
  // Texel centres sit at half-integers.
  const float x = static_cast<float>(s) * scale - 0.5f;
  const float y = static_cast<float>(t) * scale - 0.5f;
  const float fx0 = std::floor(x);
  const float fy0 = std::floor(y);
  const float ax = x - fx0;
  const float ay = y - fy0;
  int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
  int x1 = x0 + 1, y1 = y0 + 1;
  if (wrap_ == TextureWrap::kRepeat) {
    const int mask = n - 1;  // power-of-two side: two's complement AND wraps negatives too
    x0 &= mask; x1 &= mask; y0 &= mask; y1 &= mask;
  } else {
    x0 = std::clamp(x0, 0, n - 1); x1 = std::clamp(x1, 0, n - 1);
    y0 = std::clamp(y0, 0, n - 1); y1 = std::clamp(y1, 0, n - 1);
  }
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y1);
  const float top = r0[x0] + ax * (r0[x1] - r0[x0]);
  const float bot = r1[x0] + ax * (r1[x1] - r1[x0]);
  return top + ay * (bot - top);
}

float Texture::Sample(double s, double t, double footprint_texels) const {
  if (!(footprint_texels > 1.0)) return SampleLevel(0, s, t);
  // log2 by exponent and a linear fraction within the octave: exact at powers of two, which
  // is all trilinear blending needs (the blend weight is itself linear).
  int e = 0;
  const double m = std::frexp(footprint_texels, &e);  // footprint = m 2^e, m in [0.5, 1)
  const int l0 = e - 1;
  const int max_level = num_levels() - 1;
  if (l0 >= max_level) return SampleLevel(max_level, s, t);
  const float a = static_cast<float>(2.0 * m - 1.0);
  const float v0 = SampleLevel(l0, s, t);
  if (a < 1e-3f) return v0;
  return v0 + a * (SampleLevel(l0 + 1, s, t) - v0);
}

}  // namespace mdevio::sim
