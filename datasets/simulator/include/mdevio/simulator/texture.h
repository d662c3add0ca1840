// A grayscale texture with a box-filtered mip pyramid, sampled trilinearly so that
// distant or oblique surfaces are prefiltered instead of aliasing (KLT hates aliasing).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace mdevio::sim {

enum class TextureWrap { kRepeat, kClamp };

class Texture {
 public:
  // base: square CV_32F image with values in [0, 1] and a power-of-two side.
  Texture(const cv::Mat& base, TextureWrap wrap);

  // (s, t) in texels of level 0; footprint_texels: size of one pixel's footprint in
  // level-0 texels, which selects the mip level (log2) and blends the two nearest.
  float Sample(double s, double t, double footprint_texels) const;

  int size() const { return size_; }
  TextureWrap wrap() const { return wrap_; }
  const cv::Mat& level(int i) const { return levels_[static_cast<size_t>(i)]; }
  int num_levels() const { return static_cast<int>(levels_.size()); }

 private:
  float SampleLevel(int level, double s, double t) const;

  int size_ = 0;
  TextureWrap wrap_;
  std::vector<cv::Mat> levels_;  // CV_32F, level i has side size_ >> i
};

// Inline: the renderer calls these for every (sub)pixel, twice for trilinear blending.
inline float Texture::SampleLevel(int level, double s, double t) const {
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

inline float Texture::Sample(double s, double t, double footprint_texels) const {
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
