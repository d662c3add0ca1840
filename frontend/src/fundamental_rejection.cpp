#include "mdevio/frontend/fundamental_rejection.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>

namespace mdevio {

void FundamentalRansacOptions::Validate() const {
  auto fail = [](const std::string& field, double v, const char* what) {
    throw std::invalid_argument("FundamentalRansacOptions: field '" + field + "' " + what +
                                ", got " + std::to_string(v));
  };
  if (!(threshold_px > 0.0)) fail("threshold_px", threshold_px, "must be > 0");
  if (!(confidence > 0.0 && confidence < 1.0)) fail("confidence", confidence, "must be in (0, 1)");
  if (!(virtual_focal_px > 0.0)) fail("virtual_focal_px", virtual_focal_px, "must be > 0");
}

int RejectWithFundamental(const std::vector<cv::Point2d>& xy_prev,
                          const std::vector<cv::Point2d>& xy_cur,
                          const FundamentalRansacOptions& options, std::vector<unsigned char>* inlier,
                          std::vector<cv::Point2f>* scratch_prev, std::vector<cv::Point2f>* scratch_cur) {
  if (xy_prev.size() != xy_cur.size()) {
    throw std::invalid_argument("RejectWithFundamental: " + std::to_string(xy_prev.size()) +
                                " previous points but " + std::to_string(xy_cur.size()) +
                                " current points");
  }
  const std::size_t n = xy_prev.size();
  inlier->assign(n, 1);
  if (n < 8) return static_cast<int>(n);
  const double f = options.virtual_focal_px;
  scratch_prev->resize(n);
  scratch_cur->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    (*scratch_prev)[i] = cv::Point2f(static_cast<float>(f * xy_prev[i].x), static_cast<float>(f * xy_prev[i].y));
    (*scratch_cur)[i] = cv::Point2f(static_cast<float>(f * xy_cur[i].x), static_cast<float>(f * xy_cur[i].y));
  }
  const cv::Mat F = cv::findFundamentalMat(*scratch_prev, *scratch_cur,
                                           options.method == FundamentalMethod::kRansac ? static_cast<int>(cv::FM_RANSAC)
                                                                       : static_cast<int>(cv::USAC_ACCURATE),
                                           options.threshold_px, options.confidence, *inlier);
  if (F.empty()) {
    // No model found (degenerate configuration, e.g. no motion at all): keep everything rather
    // than dropping every track on a still frame.
    inlier->assign(n, 1);
    return static_cast<int>(n);
  }
  int count = 0;
  for (unsigned char m : *inlier) count += m != 0;
  return count;
}

}  // namespace mdevio
