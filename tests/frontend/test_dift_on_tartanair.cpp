// DIFT on a photoreal image with true depth: TartanAir frame 000000 (640x480 RGB, float32 metric
// depth .npy, from ../shared/data/tartanair_fragment; skipped when absent). The composition is
// checked pixel by pixel against a reference written here from the paper's definition (full sort
// for the percentiles, double arithmetic), for both variants; the corner counts are reported.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mdevio/datasets/npy.h"
#include "mdevio/frontend/dift.h"
#include "mdevio/frontend/shi_tomasi_detector.h"

namespace mdevio {
namespace {

namespace fs = std::filesystem;

double SortedPercentile(const std::vector<float>& sorted, double p) {
  const double idx = p * (sorted.size() - 1);
  const std::size_t k = static_cast<std::size_t>(idx);
  if (k + 1 >= sorted.size()) return sorted.back();
  return sorted[k] + (idx - k) * (static_cast<double>(sorted[k + 1]) - sorted[k]);
}

TEST(DiftOnTartanAir, CompositionMatchesTheDefinitionOnARealImage) {
  const fs::path root = fs::path(MDEVIO_SHARED_DATA) / "tartanair_fragment";
  const fs::path img_path = root / "image_left/000000_left.png";
  const fs::path depth_path = root / "depth_left/000000_left_depth.npy";
  if (!fs::exists(img_path) || !fs::exists(depth_path)) GTEST_SKIP() << "reference data not found at " << root;
  const cv::Mat bgr = cv::imread(img_path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  const datasets::NpyArray npy = datasets::ReadNpy(depth_path.string());
  ASSERT_EQ(npy.dtype, datasets::NpyDtype::kFloat32);
  ASSERT_EQ(npy.shape.size(), 2u);
  cv::Mat metric(static_cast<int>(npy.shape[0]), static_cast<int>(npy.shape[1]), CV_32FC1);
  std::memcpy(metric.data, npy.data.data(), npy.data.size());
  ASSERT_EQ(metric.size(), bgr.size());

  for (DiftVariant variant : {DiftVariant::kInverse, DiftVariant::kMetric}) {
    DiftOptions o;
    o.enabled = true;
    o.variant = variant;
    DiftComposer composer(o);
    cv::Mat out;
    composer.Compose(bgr, metric, DepthKind::kMetric, &out);

    // Reference, straight from the definition.
    const bool inv = variant == DiftVariant::kInverse;
    std::vector<float> q;
    for (int v = 0; v < metric.rows; ++v)
      for (int u = 0; u < metric.cols; ++u) {
        const float m = metric.at<float>(v, u);
        if (std::isfinite(m) && m > 0.0f) q.push_back(inv ? 1.0f / m : m);
      }
    std::sort(q.begin(), q.end());
    const double lo = SortedPercentile(q, 0.02), hi = SortedPercentile(q, 0.98);
    EXPECT_EQ(composer.clamp_low(), lo);
    EXPECT_EQ(composer.clamp_high(), hi);
    int mismatches = 0;
    for (int v = 0; v < bgr.rows; ++v) {
      for (int u = 0; u < bgr.cols; ++u) {
        const float m = metric.at<float>(v, u);
        int D = inv ? 0 : 255;
        if (std::isfinite(m) && m > 0.0f) {
          const double c = std::min(std::max(static_cast<double>(inv ? 1.0f / m : m), lo), hi);
          D = static_cast<int>(std::floor((c - lo) * (255.0 / (hi - lo)) + 0.5));
        }
        const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
        const int expected = (299 * p[2] + 587 * p[1] + 114 * D + 500) / 1000;
        mismatches += out.at<unsigned char>(v, u) != expected;
      }
    }
    EXPECT_EQ(mismatches, 0);

    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    ShiTomasiDetector det(ShiTomasiOptions{});
    std::vector<cv::Point2f> plain, dift;
    det.Detect(grey, cv::Mat(), 150, &plain);
    det.Detect(out, cv::Mat(), 150, &dift);
    int shared = 0;
    for (const auto& a : dift)
      for (const auto& b : plain)
        if (std::hypot(a.x - b.x, a.y - b.y) < 1.5) {
          ++shared;
          break;
        }
    std::cout << "[measured] TartanAir 000000, " << (inv ? "Inverse" : "Metric") << " DIFT: clamp [" << lo
              << ", " << hi << "], corners plain " << plain.size() << ", DIFT " << dift.size() << ", shared "
              << shared << "\n";
  }
}

}  // namespace
}  // namespace mdevio
