#include "mdevio/frontend/depth_map.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mdevio {

void CheckDepthMap(const cv::Mat& depth, const cv::Size& image_size, const char* who) {
  std::ostringstream os;
  os << who << ": depth map ";
  if (depth.empty()) {
    os << "is empty";
    throw std::invalid_argument(os.str());
  }
  if (depth.type() != CV_32FC1) {
    os << "must be CV_32FC1 (float, one channel), got type " << cv::typeToString(depth.type());
    throw std::invalid_argument(os.str());
  }
  const double aspect_image = static_cast<double>(image_size.width) / image_size.height;
  const double aspect_depth = static_cast<double>(depth.cols) / depth.rows;
  if (std::abs(aspect_depth / aspect_image - 1.0) > 0.05) {
    os << "is " << depth.cols << "x" << depth.rows << ", image is " << image_size.width << "x"
       << image_size.height << ": aspect ratios differ by more than 5%, not the same view";
    throw std::invalid_argument(os.str());
  }
}

}  // namespace mdevio
