// SimulatedDepthProvider: the simulator's network behind the provider interface — same output as
// the network called directly, BGR handled, model latency and name passed through, clear errors
// for a bad ground-truth callback.
#include "mdevio/depth/simulated_depth_provider.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace mdevio::depth {
namespace {

constexpr int kW = 64, kH = 48;

// Near on the left (1 m), far on the right (10 m).
cv::Mat RampDepth() {
  cv::Mat d(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) d.at<float>(y, x) = 1.0f + 9.0f * x / (kW - 1);
  return d;
}

cv::Mat TexturedBgr() {
  cv::Mat img(kH, kW, CV_8UC3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>((x * 7) % 256),
                                          static_cast<uchar>((y * 11) % 256),
                                          static_cast<uchar>((x * y) % 256));
  return img;
}

TEST(SimulatedDepthProvider, MatchesTheNetworkCalledDirectly) {
  const cv::Mat depth = RampDepth();
  const cv::Mat bgr = TexturedBgr();
  SimulatedDepthProvider provider(sim::StableModel(), 11, [&](int64_t) { return depth; });
  sim::SimulatedDepthNetwork direct(sim::StableModel(), 11);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  for (int k = 0; k < 3; ++k) {  // stateful: frame after frame
    const DepthPrediction p = provider.Predict(bgr, 1000 + k);
    const cv::Mat expected = direct.Predict(depth, grey);
    EXPECT_EQ(p.t_ns, 1000 + k);
    EXPECT_EQ(p.kind, DepthKind::kInverse);
    ASSERT_EQ(p.map.type(), CV_32FC1);
    ASSERT_EQ(p.map.size(), cv::Size(kW, kH));
    EXPECT_EQ(cv::norm(p.map, expected, cv::NORM_INF), 0.0) << "frame " << k;
  }
  EXPECT_EQ(provider.network().frame_count(), 3);
}

TEST(SimulatedDepthProvider, GreyAndBgrOfTheSameGreyAgree) {
  const cv::Mat depth = RampDepth();
  cv::Mat grey;
  cv::cvtColor(TexturedBgr(), grey, cv::COLOR_BGR2GRAY);
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  SimulatedDepthProvider a(sim::FlickerModel(), 3, [&](int64_t) { return depth; });
  SimulatedDepthProvider b(sim::FlickerModel(), 3, [&](int64_t) { return depth; });
  EXPECT_EQ(cv::norm(a.Predict(grey, 5).map, b.Predict(bgr, 5).map, cv::NORM_INF), 0.0);
}

TEST(SimulatedDepthProvider, NearIsLargerThanFar) {
  const cv::Mat depth = RampDepth();
  SimulatedDepthProvider provider(sim::StableModel(), 1, [&](int64_t) { return depth; });
  const cv::Mat m = provider.Predict(TexturedBgr(), 0).map;
  // Inverse depth: the 1 m column band must come out above the 10 m band (scale s > 0).
  const double near = cv::mean(m.colRange(0, 8))[0];
  const double far = cv::mean(m.colRange(kW - 8, kW))[0];
  EXPECT_GT(near, 2.0 * far) << near << " vs " << far;
}

TEST(SimulatedDepthProvider, NameAndLatencyComeFromTheModel) {
  auto gt = [](int64_t) { return RampDepth(); };
  const SimulatedDepthProvider stable(sim::StableModel(), 0, gt);
  const SimulatedDepthProvider flicker(sim::FlickerModel(), 0, gt);
  EXPECT_EQ(stable.name(), "sim:" + sim::StableModel().name);
  EXPECT_EQ(flicker.name(), "sim:" + sim::FlickerModel().name);
  EXPECT_DOUBLE_EQ(stable.latency_s(), 0.044);
  EXPECT_DOUBLE_EQ(flicker.latency_s(), 0.012);
}

TEST(SimulatedDepthProvider, BadGroundTruthIsAClearError) {
  EXPECT_THROW(SimulatedDepthProvider(sim::StableModel(), 0, nullptr), std::invalid_argument);
  sim::DepthNetworkModel bad = sim::StableModel();
  bad.distortion_grid_cols = 1;
  EXPECT_THROW(SimulatedDepthProvider(bad, 0, [](int64_t) { return RampDepth(); }),
               std::invalid_argument);

  auto expect_error = [](SimulatedDepthProvider::GroundTruthDepth gt, const std::string& what) {
    SimulatedDepthProvider p(sim::StableModel(), 0, std::move(gt));
    try {
      p.Predict(TexturedBgr(), 77);
      FAIL() << "no exception for " << what;
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_NE(msg.find("t_ns 77"), std::string::npos) << msg;
      EXPECT_NE(msg.find("sim:"), std::string::npos) << msg;
    }
  };
  expect_error([](int64_t) { return cv::Mat(); }, "empty map");
  expect_error([](int64_t) { return cv::Mat(kH / 2, kW / 2, CV_32F, cv::Scalar(2)); },
               "ground-truth depth is 32x24");
  expect_error([](int64_t) { return cv::Mat(kH, kW, CV_64F, cv::Scalar(2)); }, "CV_32FC1");
}

}  // namespace
}  // namespace mdevio::depth
