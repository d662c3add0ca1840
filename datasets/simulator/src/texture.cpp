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

}  // namespace mdevio::sim
