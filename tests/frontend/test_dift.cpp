// DIFT composition: the percentile clamp, the 8-bit mapping and the channel arithmetic checked
// exactly on small synthetic images, with NaN/Inf/non-positive pixels, both variants, other map
// resolutions, and bad input.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "mdevio/frontend/dift.h"

namespace mdevio {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// Reference percentile written independently: full sort, then numpy's linear interpolation.
double ReferencePercentile(std::vector<float> v, double p) {
  std::sort(v.begin(), v.end());
  const double idx = p * (v.size() - 1);
  const std::size_t k = static_cast<std::size_t>(std::floor(idx));
  if (k + 1 >= v.size()) return v.back();
  return v[k] + (idx - k) * (static_cast<double>(v[k + 1]) - v[k]);
}

unsigned char ReferenceD(float q, double lo, double hi) {
  const double c = std::min(std::max(static_cast<double>(q), lo), hi);
  return static_cast<unsigned char>(std::floor((c - lo) * (255.0 / (hi - lo)) + 0.5));
}

TEST(Percentile, MatchesSortedInterpolation) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3.0f, 50.0f);
  for (int n : {1, 2, 3, 7, 100, 1001}) {
    std::vector<float> v(n);
    for (float& x : v) x = u(rng);
    for (double p : {0.0, 0.02, 0.25, 0.5, 0.98, 1.0}) {
      std::vector<float> work = v;
      EXPECT_EQ(Percentile(work.data(), work.data() + n, p), ReferencePercentile(v, p))
          << "n=" << n << " p=" << p;
    }
  }
  // By hand: 0..100 -> the 2nd percentile is 2, the 98th is 98; of {0, 10}, the 2nd is 0.2.
  std::vector<float> r(101);
  for (int i = 0; i <= 100; ++i) r[i] = static_cast<float>(100 - i);
  EXPECT_DOUBLE_EQ(Percentile(r.data(), r.data() + r.size(), 0.02), 2.0);
  EXPECT_DOUBLE_EQ(Percentile(r.data(), r.data() + r.size(), 0.98), 98.0);
  std::vector<float> two{10.0f, 0.0f};
  EXPECT_NEAR(Percentile(two.data(), two.data() + 2, 0.02), 0.2, 1e-12);
}

// 12x10 inverse-depth map, values 1..120 in a shuffled order, with invalid pixels of every kind.
cv::Mat SyntheticInverseDepth(std::vector<float>* valid) {
  cv::Mat d(10, 12, CV_32FC1);
  std::vector<float> vals(120);
  for (int i = 0; i < 120; ++i) vals[i] = 0.5f + 0.25f * i;
  std::shuffle(vals.begin(), vals.end(), std::mt19937(1));
  for (int i = 0; i < 120; ++i) d.at<float>(i / 12, i % 12) = vals[i];
  d.at<float>(0, 0) = kNaN;
  d.at<float>(3, 7) = std::numeric_limits<float>::infinity();
  d.at<float>(5, 5) = 0.0f;
  d.at<float>(9, 11) = -2.0f;
  d.at<float>(2, 2) = kNaN;
  valid->clear();
  for (int i = 0; i < 120; ++i) {
    const float x = d.at<float>(i / 12, i % 12);
    if (std::isfinite(x) && x > 0.0f) valid->push_back(x);
  }
  return d;
}

TEST(DiftComposer, InverseVariantClampsToPercentilesAndMapsExactly) {
  std::vector<float> valid;
  const cv::Mat d = SyntheticInverseDepth(&valid);
  ASSERT_EQ(valid.size(), 115u);
  DiftComposer dift(DiftOptions{});
  cv::Mat d8;
  dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
  const double lo = ReferencePercentile(valid, 0.02), hi = ReferencePercentile(valid, 0.98);
  EXPECT_EQ(dift.clamp_low(), lo);
  EXPECT_EQ(dift.clamp_high(), hi);
  ASSERT_EQ(d8.type(), CV_8UC1);
  ASSERT_EQ(d8.size(), d.size());
  int n_zero = 0, n_full = 0;
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const float x = d.at<float>(v, u);
      const bool ok = std::isfinite(x) && x > 0.0f;
      const unsigned char expected = ok ? ReferenceD(x, lo, hi) : 0;  // invalid: far = 0
      EXPECT_EQ(d8.at<unsigned char>(v, u), expected) << "at (" << u << ", " << v << ") value " << x;
      n_zero += d8.at<unsigned char>(v, u) == 0;
      n_full += d8.at<unsigned char>(v, u) == 255;
    }
  }
  // The clamp saturates the tails: 2% of 115 valid values at each end (plus invalid ones at 0).
  EXPECT_GE(n_full, 2);
  EXPECT_GE(n_zero, 5 + 2);
}

TEST(DiftComposer, MetricVariantFromInverseMapInvertsPerPixel) {
  std::vector<float> valid;
  const cv::Mat d = SyntheticInverseDepth(&valid);
  DiftOptions o;
  o.variant = DiftVariant::kMetric;
  DiftComposer dift(o);
  cv::Mat d8;
  dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
  std::vector<float> metric;
  for (float x : valid) metric.push_back(1.0f / x);
  const double lo = ReferencePercentile(metric, 0.02), hi = ReferencePercentile(metric, 0.98);
  EXPECT_EQ(dift.clamp_low(), lo);
  EXPECT_EQ(dift.clamp_high(), hi);
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const float x = d.at<float>(v, u);
      const bool ok = std::isfinite(x) && x > 0.0f;
      const unsigned char expected = ok ? ReferenceD(1.0f / x, lo, hi) : 255;  // invalid: far
      EXPECT_EQ(d8.at<unsigned char>(v, u), expected) << "at (" << u << ", " << v << ")";
    }
  }
  // And a metric map in the metric variant is used as is: same D as from its inverse.
  cv::Mat m(d.size(), CV_32FC1);
  for (int i = 0; i < 120; ++i) {
    const float x = d.at<float>(i / 12, i % 12);
    m.at<float>(i / 12, i % 12) = (std::isfinite(x) && x > 0.0f) ? 1.0f / x : kNaN;
  }
  cv::Mat d8m;
  dift.NormalizeDepth(m, DepthKind::kMetric, &d8m);
  EXPECT_EQ(cv::countNonZero(d8m != d8), 0);
}

TEST(DiftComposer, ClampRangeIsExactOnLargeMapsWithTiesAndHeavyTails) {
  // The composer finds percentiles through a histogram; they must still be the exact ones.
  std::mt19937 rng(9);
  std::exponential_distribution<float> heavy(0.5f);
  std::uniform_int_distribution<int> coarse(1, 40);
  for (int trial = 0; trial < 4; ++trial) {
    cv::Mat d(240, 376, CV_32FC1);
    std::vector<float> valid;
    for (int i = 0; i < d.rows * d.cols; ++i) {
      float x = trial % 2 == 0 ? 0.01f + heavy(rng) : 0.25f * coarse(rng);  // tails / many ties
      if (i % 97 == 0) x = kNaN;
      if (i == 5 && trial == 3) x = 1e30f;
      d.at<float>(i / d.cols, i % d.cols) = x;
      if (std::isfinite(x) && x > 0.0f) valid.push_back(x);
    }
    DiftOptions o;
    o.low_percentile = trial == 1 ? 0.0 : 0.02;
    o.high_percentile = trial == 1 ? 1.0 : 0.98;
    DiftComposer dift(o);
    cv::Mat d8;
    dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
    EXPECT_EQ(dift.clamp_low(), ReferencePercentile(valid, o.low_percentile)) << "trial " << trial;
    EXPECT_EQ(dift.clamp_high(), ReferencePercentile(valid, o.high_percentile)) << "trial " << trial;
  }
}

TEST(DiftComposer, OutliersDoNotSquashTheRange) {
  // 1000 pixels uniform in [1, 2] and 1% wild values: the clamp keeps the bulk spread over 0..255.
  cv::Mat d(20, 50, CV_32FC1);
  for (int i = 0; i < 1000; ++i) d.at<float>(i / 50, i % 50) = 1.0f + i / 999.0f;
  for (int i = 0; i < 10; ++i) d.at<float>(0, 5 * i) = 1e6f;
  DiftComposer dift(DiftOptions{});
  cv::Mat d8;
  dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
  EXPECT_LT(dift.clamp_high(), 2.0);
  // The median pixel value 1.5 lands mid-range.
  EXPECT_NEAR(d8.at<unsigned char>(10, 0), 128, 4);
  EXPECT_EQ(d8.at<unsigned char>(0, 0), 255);
}

TEST(DiftComposer, GreyCompositionIsExact) {
  std::vector<float> valid;
  const cv::Mat d = SyntheticInverseDepth(&valid);
  cv::Mat grey(d.size(), CV_8UC1);
  cv::randu(grey, 0, 256);
  DiftComposer dift(DiftOptions{});
  cv::Mat d8, out;
  dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
  dift.Compose(grey, d, DepthKind::kInverse, &out);
  ASSERT_EQ(out.type(), CV_8UC1);
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const int I = grey.at<unsigned char>(v, u), D = d8.at<unsigned char>(v, u);
      // 0.886 I + 0.114 D, rounded half up; off by at most 0.5 from the real-valued formula.
      const int expected = (886 * I + 114 * D + 500) / 1000;
      EXPECT_EQ(out.at<unsigned char>(v, u), expected);
      EXPECT_LE(std::abs(out.at<unsigned char>(v, u) - (0.886 * I + 0.114 * D)), 0.5 + 1e-9);
    }
  }
  // By hand: I = 100, D = 255 -> 88.6 + 29.07 = 117.67 -> 118; I = 255, D = 255 -> 255.
  cv::Mat flat(2, 2, CV_32FC1, cv::Scalar(1.0f));
  flat.at<float>(0, 0) = 2.0f;  // the near pixel gets D = 255, the others D = 0
  cv::Mat img(2, 2, CV_8UC1, cv::Scalar(100));
  img.at<unsigned char>(1, 1) = 255;
  dift.Compose(img, flat, DepthKind::kInverse, &out);
  EXPECT_EQ(out.at<unsigned char>(0, 0), 118);
  EXPECT_EQ(out.at<unsigned char>(0, 1), 89);   // 88.6
  EXPECT_EQ(out.at<unsigned char>(1, 1), 226);  // 225.93
}

TEST(DiftComposer, ColourCompositionReplacesBlueByDepth) {
  std::vector<float> valid;
  const cv::Mat d = SyntheticInverseDepth(&valid);
  cv::Mat bgr(d.size(), CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  DiftComposer dift(DiftOptions{});
  cv::Mat d8, out, out2;
  dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
  dift.Compose(bgr, d, DepthKind::kInverse, &out);
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
      const int expected = (299 * p[2] + 587 * p[1] + 114 * d8.at<unsigned char>(v, u) + 500) / 1000;
      EXPECT_EQ(out.at<unsigned char>(v, u), expected);
    }
  }
  // The camera's blue channel plays no part.
  cv::Mat other = bgr.clone();
  std::vector<cv::Mat> ch;
  cv::split(other, ch);
  ch[0].setTo(7);
  cv::merge(ch, other);
  dift.Compose(other, d, DepthKind::kInverse, &out2);
  EXPECT_EQ(cv::countNonZero(out != out2), 0);
}

TEST(DiftComposer, MapOfAnotherResolutionIsResizedBilinearly) {
  cv::Mat d(12, 16, CV_32FC1);
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) d.at<float>(v, u) = 1.0f + 0.1f * u + 0.05f * v;
  d.at<float>(4, 4) = kNaN;
  cv::Mat img(24, 32, CV_8UC1, cv::Scalar(50));
  DiftComposer dift(DiftOptions{});
  cv::Mat d8, up, out;
  dift.NormalizeDepth(d, DepthKind::kInverse, &d8);
  cv::resize(d8, up, img.size(), 0, 0, cv::INTER_LINEAR);
  dift.Compose(img, d, DepthKind::kInverse, &out);
  ASSERT_EQ(out.size(), img.size());
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u)
      EXPECT_EQ(out.at<unsigned char>(v, u), (886 * 50 + 114 * up.at<unsigned char>(v, u) + 500) / 1000);
}

TEST(DiftComposer, DegenerateMapsGiveConstantFarValue) {
  DiftComposer dift(DiftOptions{});
  cv::Mat d8;
  cv::Mat all_nan(4, 6, CV_32FC1, cv::Scalar(kNaN));
  dift.NormalizeDepth(all_nan, DepthKind::kInverse, &d8);
  EXPECT_EQ(cv::countNonZero(d8), 0);
  EXPECT_TRUE(std::isnan(dift.clamp_low()));
  cv::Mat constant(4, 6, CV_32FC1, cv::Scalar(3.0f));
  dift.NormalizeDepth(constant, DepthKind::kInverse, &d8);
  EXPECT_EQ(cv::countNonZero(d8), 0);
}

template <typename F>
void ExpectInvalid(F f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument mentioning " << needle;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(DiftComposer, BadInputThrowsClearErrors) {
  DiftComposer dift(DiftOptions{});
  cv::Mat out;
  const cv::Mat depth(48, 64, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(1));
  ExpectInvalid([&] { dift.Compose(cv::Mat(), depth, DepthKind::kInverse, &out); }, "empty");
  ExpectInvalid([&] { dift.Compose(cv::Mat(48, 64, CV_16UC1), depth, DepthKind::kInverse, &out); },
                "CV_8UC1");
  ExpectInvalid([&] { dift.Compose(grey, cv::Mat(48, 64, CV_64FC1), DepthKind::kInverse, &out); },
                "CV_32FC1");
  ExpectInvalid([&] { dift.Compose(grey, cv::Mat(), DepthKind::kInverse, &out); }, "empty");
  ExpectInvalid([&] { dift.Compose(grey, cv::Mat(64, 64, CV_32FC1), DepthKind::kInverse, &out); },
                "aspect");
  DiftOptions o;
  o.high_percentile = 0.01;
  ExpectInvalid([&] { DiftComposer bad(o); }, "high_percentile");
  o = DiftOptions{};
  o.low_percentile = -0.1;
  ExpectInvalid([&] { DiftComposer bad(o); }, "low_percentile");
}

}  // namespace
}  // namespace mdevio
