// A grayscale texture with a box-filtered mip pyramid, sampled trilinearly so that
// distant or oblique surfaces are prefiltered instead of aliasing (KLT hates aliasing).
#pragma once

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

}  // namespace mdevio::sim
