// A monocular depth network in ONNX format run with OpenCV's dnn module on the CPU, with
// Depth-Anything-V2-Small's input convention: RGB, ImageNet mean/std, sides multiples of 14
// (the ViT patch size). docs/depth.md says how to export a network and what Debian 12's
// OpenCV 4.6 can run (not, as measured there, a full ViT export).
//
// Per frame:
//   1. Network input size: the shorter image side becomes input_side, the longer one keeps the
//      aspect ratio and is rounded to the NEAREST multiple of 14 (>= 14). 752x480 with 518 ->
//      812x518 (752 * 518 / 480 = 811.5 -> 58 * 14). A model exported with a fixed input size
//      must have been exported at exactly this size (InputSizeFor tells it).
//   2. Grey images are replicated to 3 channels; BGR -> RGB when swap_rb; bilinear resize
//      (cv::INTER_LINEAR); x / 255; (x - mean[c]) / std[c] per RGB channel; NCHW float32
//      (1, 3, H, W).
//   3. The output must hold one map: shape (1, H', W'), (1, 1, H', W') or (H', W'); it is
//      resized bilinearly to the image size and returned as CV_32FC1 of kind output_kind
//      (relative inverse depth for Depth-Anything-style networks).
//
// Example:
//   OnnxDepthOptions o;
//   o.model_path = "/models/depth_anything_v2_vits_518x812.onnx";
//   auto provider = std::make_unique<OnnxDepthProvider>(o);
//
// Thread safety: one thread at a time (cv::dnn::Net is not re-entrant; the worker's thread).
#pragma once

#include <array>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/depth/depth_provider.h"

namespace mdevio::depth {

struct OnnxDepthOptions {
  std::string model_path;  // .onnx file
  int input_side = 518;    // shorter side of the network input; a positive multiple of 14
  // Per RGB channel, applied to x / 255 (ImageNet statistics, as Depth-Anything was trained).
  std::array<double, 3> mean{0.485, 0.456, 0.406};
  std::array<double, 3> stddev{0.229, 0.224, 0.225};  // each > 0
  DepthKind output_kind = DepthKind::kInverse;     // what the network outputs
  double latency_s = 0.044;  // reported by latency_s() for offline runs (paper: VDA on a Jetson)
  bool swap_rb = true;  // images arrive BGR (OpenCV order); Depth-Anything wants RGB

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

// The network input size (width, height) for an image of image_size (see step 1 above).
cv::Size InputSizeFor(const cv::Size& image_size, int input_side);

// Step 2 above: the (1, 3, H, W) CV_32F blob the network receives for `image`
// (CV_8UC1 or CV_8UC3). Public so that tests and tools can reproduce the input exactly.
cv::Mat PrepareDepthNetworkInput(const cv::Mat& image, const OnnxDepthOptions& options);

class OnnxDepthProvider : public DepthProvider {
 public:
  // Validates the options and loads the model. Throws std::invalid_argument for bad options,
  // std::runtime_error naming the path for a missing or unreadable/corrupt model.
  explicit OnnxDepthProvider(const OnnxDepthOptions& options);
  ~OnnxDepthProvider() override;

  // Throws std::runtime_error naming the model and the frame when the network fails or its
  // output has an unexpected shape (the message gives the shape).
  DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override;
  std::string name() const override { return name_; }  // "onnx:" + the model's file name
  double latency_s() const override { return options_.latency_s; }
  const OnnxDepthOptions& options() const { return options_; }

 private:
  struct Net;  // cv::dnn::Net, kept out of the header (dnn is a private dependency)
  OnnxDepthOptions options_;
  std::string name_;
  std::unique_ptr<Net> net_;
};

}  // namespace mdevio::depth
