#include "mdevio/depth/onnx_depth_provider.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

namespace mdevio::depth {
namespace {

constexpr int kPatch = 14;  // ViT patch size of Depth-Anything's DINOv2 encoder

std::string ShapeString(const cv::Mat& m) {
  std::string s = "(";
  for (int i = 0; i < m.dims; ++i) s += (i ? ", " : "") + std::to_string(m.size[i]);
  return s + ")";
}

}  // namespace

void OnnxDepthOptions::Validate() const {
  const std::string p = "OnnxDepthOptions.";
  if (model_path.empty()) throw std::invalid_argument(p + "model_path is empty");
  if (input_side <= 0 || input_side % kPatch != 0)
    throw std::invalid_argument(p + "input_side must be a positive multiple of 14, got " +
                                std::to_string(input_side));
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(mean[c]))
      throw std::invalid_argument(p + "mean[" + std::to_string(c) + "] must be finite");
    if (!std::isfinite(stddev[c]) || stddev[c] <= 0)
      throw std::invalid_argument(p + "stddev[" + std::to_string(c) + "] must be finite and > 0, got " +
                                  std::to_string(stddev[c]));
  }
  if (!std::isfinite(latency_s) || latency_s < 0)
    throw std::invalid_argument(p + "latency_s must be finite and >= 0, got " +
                                std::to_string(latency_s));
}

cv::Size InputSizeFor(const cv::Size& image_size, int input_side) {
  if (image_size.width <= 0 || image_size.height <= 0 || input_side <= 0)
    throw std::invalid_argument("InputSizeFor: sizes must be positive");
  const bool landscape = image_size.width >= image_size.height;
  const double short_side = landscape ? image_size.height : image_size.width;
  const double long_side = landscape ? image_size.width : image_size.height;
  const double scaled = long_side * input_side / short_side;
  const int rounded = std::max(kPatch, static_cast<int>(std::lround(scaled / kPatch)) * kPatch);
  return landscape ? cv::Size(rounded, input_side) : cv::Size(input_side, rounded);
}

cv::Mat PrepareDepthNetworkInput(const cv::Mat& image, const OnnxDepthOptions& options) {
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3))
    throw std::invalid_argument("PrepareDepthNetworkInput: image must be a non-empty CV_8UC1 "
                                "or CV_8UC3");
  cv::Mat colour;
  if (image.channels() == 1) {
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  } else if (options.swap_rb) {
    cv::cvtColor(image, colour, cv::COLOR_BGR2RGB);
  } else {
    colour = image;
  }
  // Resize in float so the network sees interpolated values, not 8-bit re-quantized ones.
  cv::Mat unit;
  colour.convertTo(unit, CV_32F, 1.0 / 255.0);
  const cv::Size input = InputSizeFor(image.size(), options.input_side);
  cv::Mat resized;
  cv::resize(unit, resized, input, 0, 0, cv::INTER_LINEAR);
  const int sizes[] = {1, 3, input.height, input.width};
  cv::Mat blob(4, sizes, CV_32F);
  std::vector<cv::Mat> planes;
  cv::split(resized, planes);
  for (int c = 0; c < 3; ++c) {
    cv::Mat dst(input.height, input.width, CV_32F, blob.ptr<float>(0, c));
    const double s = 1.0 / options.stddev[c];
    planes[c].convertTo(dst, CV_32F, s, -options.mean[c] * s);  // (x - mean) / std
  }
  return blob;
}

struct OnnxDepthProvider::Net {
  cv::dnn::Net net;
};

OnnxDepthProvider::OnnxDepthProvider(const OnnxDepthOptions& options)
    : options_(options), net_(std::make_unique<Net>()) {
  options_.Validate();
  name_ = "onnx:" + std::filesystem::path(options_.model_path).filename().string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(options_.model_path, ec))
    throw std::runtime_error(name_ + ": model file " + options_.model_path + " does not exist");
  try {
    net_->net = cv::dnn::readNetFromONNX(options_.model_path);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(name_ + ": cannot load the ONNX model " + options_.model_path +
                             " (corrupt, or an operator OpenCV " CV_VERSION
                             " cannot import): " + e.what());
  }
  if (net_->net.empty())
    throw std::runtime_error(name_ + ": OpenCV read an empty network from " +
                             options_.model_path);
  net_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
}

OnnxDepthProvider::~OnnxDepthProvider() = default;

DepthPrediction OnnxDepthProvider::Predict(const cv::Mat& image, int64_t t_ns) {
  const std::string frame = " (frame t_ns " + std::to_string(t_ns) + ")";
  const cv::Mat blob = PrepareDepthNetworkInput(image, options_);
  cv::Mat out;
  try {
    net_->net.setInput(blob);
    out = net_->net.forward();
  } catch (const cv::Exception& e) {
    throw std::runtime_error(name_ + ": the network failed on a " + ShapeString(blob) +
                             " input" + frame + ": " + e.what());
  }
  // One map: (1, H, W), (1, 1, H, W) or (H, W).
  int h = 0, w = 0;
  if (out.dims == 4 && out.size[0] == 1 && out.size[1] == 1) {
    h = out.size[2];
    w = out.size[3];
  } else if (out.dims == 3 && out.size[0] == 1) {
    h = out.size[1];
    w = out.size[2];
  } else if (out.dims == 2 && out.channels() == 1) {
    h = out.size[0];
    w = out.size[1];
  }
  if (h <= 0 || w <= 0 || out.depth() != CV_32F)
    throw std::runtime_error(name_ + ": unexpected network output of shape " + ShapeString(out) +
                             " (type " + std::to_string(out.type()) +
                             "); expected float (1, H, W) or (1, 1, H, W)" + frame);
  const cv::Mat map_net(h, w, CV_32F, out.ptr<float>());  // view into the network's buffer
  DepthPrediction p;
  p.t_ns = t_ns;
  p.kind = options_.output_kind;
  if (map_net.size() == image.size()) {
    p.map = map_net.clone();
  } else {
    cv::resize(map_net, p.map, image.size(), 0, 0, cv::INTER_LINEAR);
  }
  return p;
}

}  // namespace mdevio::depth
