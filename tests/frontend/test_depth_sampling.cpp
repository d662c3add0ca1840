// Robust depth sampling at features: exact values on small synthetic maps, NaN handling, borders,
// and maps of another resolution than the image.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "mdevio/frontend/depth_sampling.h"

namespace mdevio {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// value = 1 + u + 100 v: every pixel distinct and its position readable from its value.
cv::Mat Ramp(int cols, int rows) {
  cv::Mat m(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v)
    for (int u = 0; u < cols; ++u) m.at<float>(v, u) = 1.0f + u + 100.0f * v;
  return m;
}

TEST(SampleDepth, Median3x3IsExactAndIgnoresInvalidPixels) {
  cv::Mat d = Ramp(20, 10);
  const cv::Size size(20, 10);
  // Centre (5, 4): the 3x3 values are 1 + {4,5,6} + 100 {3,4,5}; median = centre = 406.
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {5.0, 4.0}, size), 406.0f);
  // Sub-pixel positions round to the nearest pixel centre.
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {5.4, 3.6}, size), 406.0f);
  // Invalidate the centre (NaN) and the row above (0, -1, Inf): five valid values remain,
  // 405 407 505 506 507, median 505.
  d.at<float>(4, 5) = kNaN;
  d.at<float>(3, 4) = 0.0f;
  d.at<float>(3, 5) = -1.0f;
  d.at<float>(3, 6) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {5.0, 4.0}, size), 505.0f);
  // Four invalid of nine leaves five: still a majority. One more makes it NaN.
  d.at<float>(5, 6) = kNaN;
  EXPECT_TRUE(std::isnan(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {5.0, 4.0}, size)));
}

TEST(SampleDepth, EvenCountMedianAveragesTheMiddlePair) {
  cv::Mat d = Ramp(20, 10);
  d.at<float>(4, 4) = kNaN;  // drops 405: 305 306 307 406 407 505 506 507, middle pair 406, 407
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {5.0, 4.0}, {20, 10}), 406.5f);
}

TEST(SampleDepth, MaxInverse5x5TakesTheNearestValue) {
  cv::Mat d = Ramp(20, 10);
  const cv::Size size(20, 10);
  // 5x5 around (5, 4): u 3..7, v 2..6. Inverse depth: max = 1 + 7 + 600.
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMaxInverse5x5, {5.0, 4.0}, size), 608.0f);
  // Metric depth: nearest = min = 1 + 3 + 200.
  EXPECT_EQ(SampleDepth(d, DepthKind::kMetric, DepthSampling::kMaxInverse5x5, {5.0, 4.0}, size), 204.0f);
  d.at<float>(6, 7) = kNaN;  // the max is invalid: next is (6, 6)
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMaxInverse5x5, {5.0, 4.0}, size), 607.0f);
  // Patches are clipped at the border, never read outside.
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMaxInverse5x5, {0.0, 0.0}, size), 203.0f);
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {19.0, 9.0}, size), 1.0f + 18.5f + 850.0f);
  cv::Mat all_nan(10, 20, CV_32FC1, cv::Scalar(kNaN));
  EXPECT_TRUE(std::isnan(SampleDepth(all_nan, DepthKind::kInverse, DepthSampling::kMaxInverse5x5, {5.0, 4.0}, size)));
}

TEST(SampleDepth, ScalesCoordinatesForMapsOfAnotherResolution) {
  // Map at half resolution: image pixel (11, 7) -> map (5.25, 3.25) -> nearest (5, 3).
  const cv::Mat d = Ramp(20, 10);
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {11.0, 7.0}, {40, 20}), 306.0f);
  // Image pixel (10, 6) -> map (4.75, 2.75) -> (5, 3) as well.
  EXPECT_EQ(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {10.0, 6.0}, {40, 20}), 306.0f);
}

TEST(SampleDepth, NoneEmptyOrNonFiniteGiveNaN) {
  const cv::Mat d = Ramp(20, 10);
  EXPECT_TRUE(std::isnan(SampleDepth(d, DepthKind::kInverse, DepthSampling::kNone, {5.0, 4.0}, {20, 10})));
  EXPECT_TRUE(std::isnan(SampleDepth(cv::Mat(), DepthKind::kInverse, DepthSampling::kMedian3x3, {5.0, 4.0}, {20, 10})));
  EXPECT_TRUE(std::isnan(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {NAN, 4.0}, {20, 10})));
  EXPECT_TRUE(std::isnan(SampleDepth(d, DepthKind::kInverse, DepthSampling::kMedian3x3, {500.0, 4.0}, {20, 10})));
}

}  // namespace
}  // namespace mdevio
