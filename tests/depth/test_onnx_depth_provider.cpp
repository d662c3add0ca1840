// OnnxDepthProvider on tests/data/tiny_depth.onnx (scripts/make_tiny_depth_onnx.py), whose output
// is a known function of its input:
//   out = Resize2x_linear_half_pixel(AvgPool2x2(softplus(0.30 R' - 0.20 G' + 0.50 B' + 1.0)))
// on the normalized channels R', G', B' of the network input. The test recomputes it in C++ from
// the provider's own preprocessing (itself checked on constant images against the formula),
// resizes it to the image like the provider, and compares.
#include "mdevio/depth/onnx_depth_provider.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

namespace mdevio::depth {
namespace {

const std::string kModel = std::string(MDEVIO_SOURCE_DIR) + "/tests/data/tiny_depth.onnx";
const std::string kBadShapeModel =
    std::string(MDEVIO_SOURCE_DIR) + "/tests/data/tiny_depth_bad_shape.onnx";

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

// A BGR image with different structure in each channel, so a channel swap would show.
cv::Mat TestImage(int w, int h) {
  cv::Mat img(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(
          static_cast<uchar>(128 + 100 * std::sin(0.3 * x)),       // B
          static_cast<uchar>(255 * y / (h - 1)),                   // G
          static_cast<uchar>(128 + 120 * std::cos(0.2 * (x + y))));  // R
  return img;
}

// The tiny model's function on a (1, 3, H, W) blob, at the network's resolution.
cv::Mat TinyModel(const cv::Mat& blob) {
  const int h = blob.size[2], w = blob.size[3];
  const cv::Mat r(h, w, CV_32F, const_cast<float*>(blob.ptr<float>(0, 0)));
  const cv::Mat g(h, w, CV_32F, const_cast<float*>(blob.ptr<float>(0, 1)));
  const cv::Mat b(h, w, CV_32F, const_cast<float*>(blob.ptr<float>(0, 2)));
  cv::Mat s(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double c = 0.30 * r.at<float>(y, x) - 0.20 * g.at<float>(y, x) +
                       0.50 * b.at<float>(y, x) + 1.0;
      s.at<float>(y, x) = static_cast<float>(std::log1p(std::exp(c)));
    }
  cv::Mat pooled(h / 2, w / 2, CV_32F);
  for (int y = 0; y < h / 2; ++y)
    for (int x = 0; x < w / 2; ++x)
      pooled.at<float>(y, x) = 0.25f * (s.at<float>(2 * y, 2 * x) + s.at<float>(2 * y, 2 * x + 1) +
                                        s.at<float>(2 * y + 1, 2 * x) +
                                        s.at<float>(2 * y + 1, 2 * x + 1));
  // An exact x2 up-sample: OpenCV's bilinear resize uses the same half-pixel centres and edge
  // clamping as ONNX Resize(linear, half_pixel).
  cv::Mat up;
  cv::resize(pooled, up, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  return up;
}

TEST(OnnxDepthProvider, InputSizeKeepsTheAspectRatioInMultiplesOf14) {
  EXPECT_EQ(InputSizeFor({752, 480}, 518), cv::Size(812, 518));  // 811.5 -> 58 * 14
  EXPECT_EQ(InputSizeFor({480, 752}, 518), cv::Size(518, 812));
  EXPECT_EQ(InputSizeFor({640, 480}, 518), cv::Size(686, 518));  // 690.7 -> 49 * 14
  EXPECT_EQ(InputSizeFor({100, 30}, 14), cv::Size(42, 14));      // 46.7 -> 3 * 14
  EXPECT_EQ(InputSizeFor({61, 45}, 28), cv::Size(42, 28));       // 37.96 -> 3 * 14
  EXPECT_EQ(InputSizeFor({50, 50}, 28), cv::Size(28, 28));
}

TEST(OnnxDepthProvider, PreprocessingIsRgbImagenetNchw) {
  OnnxDepthOptions o;
  o.model_path = kModel;
  o.input_side = 28;
  const cv::Mat bgr(37, 50, CV_8UC3, cv::Scalar(10, 100, 200));  // B, G, R
  const cv::Mat blob = PrepareDepthNetworkInput(bgr, o);
  ASSERT_EQ(blob.dims, 4);
  ASSERT_EQ(blob.type(), CV_32F);
  EXPECT_EQ(blob.size[0], 1);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_EQ(blob.size[2], 28);
  EXPECT_EQ(blob.size[3], 42);  // 50 * 28 / 37 = 37.8 -> 42
  const double rgb[3] = {200, 100, 10};
  for (int c = 0; c < 3; ++c) {
    const double expected = (rgb[c] / 255.0 - o.mean[c]) / o.stddev[c];
    const cv::Mat plane(28, 42, CV_32F, const_cast<float*>(blob.ptr<float>(0, c)));
    double lo = 0, hi = 0;
    cv::minMaxLoc(plane, &lo, &hi);
    EXPECT_NEAR(lo, expected, 1e-5) << "channel " << c;
    EXPECT_NEAR(hi, expected, 1e-5) << "channel " << c;
  }
  // swap_rb off: the channels stay in the image's order.
  o.swap_rb = false;
  const cv::Mat kept = PrepareDepthNetworkInput(bgr, o);
  EXPECT_NEAR(kept.ptr<float>(0, 0)[0], (10 / 255.0 - o.mean[0]) / o.stddev[0], 1e-5);
  // Grey: the same value in all three channels before normalization.
  const cv::Mat grey(37, 50, CV_8UC1, cv::Scalar(90));
  const cv::Mat g = PrepareDepthNetworkInput(grey, o);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(g.ptr<float>(0, c)[5], (90 / 255.0 - o.mean[c]) / o.stddev[c], 1e-5);
}

TEST(OnnxDepthProvider, OutputIsTheModelsFunctionAtImageSize) {
  OnnxDepthOptions o;
  o.model_path = kModel;
  o.input_side = 28;
  o.output_kind = DepthKind::kInverse;
  OnnxDepthProvider provider(o);
  EXPECT_EQ(provider.name(), "onnx:tiny_depth.onnx");
  EXPECT_DOUBLE_EQ(provider.latency_s(), 0.044);
  for (const cv::Size size : {cv::Size(61, 45), cv::Size(45, 61)}) {  // neither a multiple of 14
    const cv::Mat image = TestImage(size.width, size.height);
    const DepthPrediction p = provider.Predict(image, 123);
    EXPECT_EQ(p.t_ns, 123);
    EXPECT_EQ(p.kind, DepthKind::kInverse);
    ASSERT_EQ(p.map.type(), CV_32FC1);
    ASSERT_EQ(p.map.size(), size);
    cv::Mat expected;
    cv::resize(TinyModel(PrepareDepthNetworkInput(image, o)), expected, size, 0, 0,
               cv::INTER_LINEAR);
    // float32 through two evaluation orders: a few ulp of values ~1..3 (2-5e-7 measured with
    // Python cv2 on the same model).
    EXPECT_LE(cv::norm(p.map, expected, cv::NORM_INF), 1e-4) << size;
    double lo = 0, hi = 0;
    cv::minMaxLoc(p.map, &lo, &hi);
    EXPECT_GT(lo, 0.0);       // softplus: positive everywhere
    EXPECT_GT(hi - lo, 0.1);  // and the image's structure is in it
  }
  // Grey images and the default input side (752x480 -> 812x518 network input).
  OnnxDepthOptions d;
  d.model_path = kModel;
  OnnxDepthProvider full(d);
  cv::Mat grey;
  cv::cvtColor(TestImage(752, 480), grey, cv::COLOR_BGR2GRAY);
  const DepthPrediction p = full.Predict(grey, 0);
  ASSERT_EQ(p.map.size(), cv::Size(752, 480));
  cv::Mat expected;
  cv::resize(TinyModel(PrepareDepthNetworkInput(grey, d)), expected, grey.size(), 0, 0,
             cv::INTER_LINEAR);
  EXPECT_LE(cv::norm(p.map, expected, cv::NORM_INF), 1e-4);
}

TEST(OnnxDepthProvider, MissingOrCorruptModelIsNamed) {
  OnnxDepthOptions o;
  o.model_path = "/nonexistent/depth_anything_v2_vits.onnx";
  std::string msg = MessageOf([&] { OnnxDepthProvider p(o); });
  EXPECT_NE(msg.find("/nonexistent/depth_anything_v2_vits.onnx"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;

  const std::string corrupt = (std::filesystem::temp_directory_path() /
                               ("mdevio_corrupt_" + std::to_string(::getpid()) + ".onnx"))
                                  .string();
  std::ofstream(corrupt, std::ios::binary) << "this is not a protobuf \x01\x02\x03";
  o.model_path = corrupt;
  msg = MessageOf([&] { OnnxDepthProvider p(o); });
  std::filesystem::remove(corrupt);
  EXPECT_NE(msg.find(corrupt), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot load"), std::string::npos) << msg;
}

TEST(OnnxDepthProvider, OutputOfAnotherShapeIsNamed) {
  OnnxDepthOptions o;
  o.model_path = kBadShapeModel;  // three output channels
  o.input_side = 28;
  OnnxDepthProvider provider(o);
  const std::string msg = MessageOf([&] { provider.Predict(TestImage(61, 45), 9); });
  EXPECT_NE(msg.find("unexpected network output of shape (1, 3, 28, 42)"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("t_ns 9"), std::string::npos) << msg;
}

TEST(OnnxDepthProvider, OptionsValidateNameTheField) {
  auto message = [](const OnnxDepthOptions& o) { return MessageOf([&] { o.Validate(); }); };
  OnnxDepthOptions o;
  EXPECT_NE(message(o).find("model_path"), std::string::npos);
  o.model_path = kModel;
  EXPECT_NO_THROW(o.Validate());
  for (int side : {0, -14, 500, 13}) {
    o.input_side = side;
    EXPECT_NE(message(o).find("input_side"), std::string::npos) << side;
  }
  o.input_side = 518;
  o.stddev[1] = 0;
  EXPECT_NE(message(o).find("stddev[1]"), std::string::npos);
  o.stddev[1] = 0.224;
  o.mean[2] = std::nan("");
  EXPECT_NE(message(o).find("mean[2]"), std::string::npos);
  o.mean[2] = 0.406;
  o.latency_s = -0.1;
  EXPECT_NE(message(o).find("latency_s"), std::string::npos);
  o.latency_s = 0.044;
  EXPECT_THROW(OnnxDepthProvider{o}.Predict(cv::Mat(), 0), std::invalid_argument);
}

}  // namespace
}  // namespace mdevio::depth
