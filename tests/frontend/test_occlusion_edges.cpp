// OcclusionEdgeMasker on maps whose edges are known: a step in inverse depth is an edge exactly
// over the window's reach, a smooth ramp (a crease) is not, metric maps are inverted, invalid
// pixels count as far, a half-resolution map is scaled to the image, and bad options are named.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mdevio/frontend/occlusion_edges.h"

namespace mdevio {
namespace {

constexpr int kW = 64, kH = 48;

// Inverse depth `near` left of column `step`, `far` from it on.
cv::Mat Step(int step, float near_v, float far_v, cv::Size size = cv::Size(kW, kH)) {
  cv::Mat m(size, CV_32FC1, cv::Scalar(far_v));
  m.colRange(0, step).setTo(near_v);
  return m;
}

// Columns whose mask value is 0 (edge) on row r, as a bit string for readable failures.
std::string Row(const cv::Mat& mask, int r) {
  std::string s;
  for (int u = 0; u < mask.cols; ++u) s += mask.at<unsigned char>(r, u) ? '.' : '#';
  return s;
}

TEST(OcclusionEdges, AStepIsAnEdgeExactlyWithinTheRadius) {
  OcclusionEdgeMasker masker({0.2, 3});
  cv::Mat mask;
  masker.Compute(Step(30, 1.0f, 0.5f), DepthKind::kInverse, cv::Size(kW, kH), &mask);
  ASSERT_EQ(mask.size(), cv::Size(kW, kH));
  ASSERT_EQ(mask.type(), CV_8UC1);
  // A window around u reaches columns u-3..u+3: it straddles the step (between 29 and 30) for
  // u = 27..32.
  std::string expected(kW, '.');
  for (int u = 27; u <= 32; ++u) expected[u] = '#';
  for (int r = 0; r < kH; ++r) ASSERT_EQ(Row(mask, r), expected) << "row " << r;
}

TEST(OcclusionEdges, TheRatioDecidesWhatAJumpIs) {
  cv::Mat mask;
  // A 15 % jump: an edge at ratio 0.1, none at 0.2.
  OcclusionEdgeMasker({0.1, 2}).Compute(Step(30, 1.15f, 1.0f), DepthKind::kInverse,
                                        cv::Size(kW, kH), &mask);
  EXPECT_EQ(cv::countNonZero(mask == 0), 4 * kH);
  OcclusionEdgeMasker({0.2, 2}).Compute(Step(30, 1.15f, 1.0f), DepthKind::kInverse,
                                        cv::Size(kW, kH), &mask);
  EXPECT_EQ(cv::countNonZero(mask == 0), 0);
}

TEST(OcclusionEdges, ASmoothCreaseIsNoEdge) {
  // A floor-like ramp: inverse depth falls 1 % per column, 6 % across a window (radius 3).
  cv::Mat ramp(kH, kW, CV_32FC1);
  for (int r = 0; r < kH; ++r)
    for (int u = 0; u < kW; ++u) ramp.at<float>(r, u) = 2.0f * std::pow(0.99f, static_cast<float>(u));
  cv::Mat mask;
  OcclusionEdgeMasker({0.2, 3}).Compute(ramp, DepthKind::kInverse, cv::Size(kW, kH), &mask);
  EXPECT_EQ(cv::countNonZero(mask == 0), 0);
}

TEST(OcclusionEdges, MetricMapsAreInvertedAndInvalidPixelsAreFar) {
  cv::Mat mask;
  // Metric depth 1 m left, 2 m right: the same edge as inverse depth 1 / 0.5.
  OcclusionEdgeMasker masker({0.2, 3});
  cv::Mat metric = Step(30, 1.0f, 2.0f);
  masker.Compute(metric, DepthKind::kMetric, cv::Size(kW, kH), &mask);
  EXPECT_EQ(Row(mask, 10).substr(26, 8), ".######.");
  // A NaN hole in a constant map: its rim (and the hole) are edges, the rest is not.
  cv::Mat flat(kH, kW, CV_32FC1, cv::Scalar(0.5f));
  flat(cv::Rect(20, 20, 4, 4)).setTo(std::numeric_limits<float>::quiet_NaN());
  masker.Compute(flat, DepthKind::kInverse, cv::Size(kW, kH), &mask);
  EXPECT_EQ(cv::countNonZero(mask == 0), 10 * 10);  // the 4x4 hole grown by 3 on each side
  EXPECT_EQ(mask.at<unsigned char>(21, 21), 0);
  EXPECT_EQ(mask.at<unsigned char>(21, 27), 255);
}

TEST(OcclusionEdges, AHalfResolutionMapIsScaledToTheImage) {
  cv::Mat mask;
  OcclusionEdgeMasker({0.2, 1}).Compute(Step(15, 1.0f, 0.5f, cv::Size(kW / 2, kH / 2)),
                                        DepthKind::kInverse, cv::Size(kW, kH), &mask);
  ASSERT_EQ(mask.size(), cv::Size(kW, kH));
  // Map columns 14 and 15 are edges; at twice the resolution, image columns 28..31.
  std::string expected(kW, '.');
  for (int u = 28; u <= 31; ++u) expected[u] = '#';
  EXPECT_EQ(Row(mask, 7), expected);
}

TEST(OcclusionEdges, BadOptionsAndMapsAreNamed) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([] { OcclusionEdgeMasker({-0.1, 3}); }).find("'ratio'"), std::string::npos);
  EXPECT_NE(message([] { OcclusionEdgeMasker({0.2, 0}); }).find("'radius_px'"), std::string::npos);
  OcclusionEdgeMasker masker({0.2, 3});
  cv::Mat mask;
  const cv::Mat wrong_type(kH, kW, CV_8UC1, cv::Scalar(1));
  EXPECT_NE(message([&] { masker.Compute(wrong_type, DepthKind::kInverse, cv::Size(kW, kH), &mask); })
                .find("OcclusionEdgeMasker::Compute"),
            std::string::npos);
  const cv::Mat wrong_aspect(kH, 2 * kW, CV_32FC1, cv::Scalar(1));
  EXPECT_NE(message([&] { masker.Compute(wrong_aspect, DepthKind::kInverse, cv::Size(kW, kH), &mask); })
                .find("OcclusionEdgeMasker::Compute"),
            std::string::npos);
}

}  // namespace
}  // namespace mdevio
