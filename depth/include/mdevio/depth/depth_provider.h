// One interface for every source of monocular depth (paper section 3.1): an image and its
// timestamp in, a dense map out, tagged with what it holds and the frame it belongs to.
//
// Back-ends (one header each): OnnxDepthProvider (a network through OpenCV's dnn module),
// FileDepthProvider (precomputed maps matched by timestamp), SimulatedDepthProvider (the
// simulator's stable and flicker networks). DepthWorker (depth_worker.h) runs any of them off
// the estimator's thread.
//
// Thread safety: a provider is driven by one thread at a time (the worker's), frames in time
// order; providers may be stateful (video networks, the simulated AR(1) error state).
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/frontend/depth_map.h"

namespace mdevio::depth {

struct DepthPrediction {
  int64_t t_ns = 0;  // stamp of the frame the map was computed from
  // CV_32FC1, the image's size (or another size of the same aspect ratio, see depth_map.h);
  // NaN, Inf and <= 0 mark pixels without a value. Empty: no map for this frame (a file
  // provider without a file for it, a provider that failed); `error` then says why.
  cv::Mat map;
  // kInverse: relative inverse depth, known up to scale s > 0 and shift t (affine-invariant
  // networks); kMetric: metric z-depth in metres (or a positive multiple of it).
  DepthKind kind = DepthKind::kInverse;
  std::string error;   // why `map` is empty, when it is
  double compute_ms = 0;  // wall-clock cost of Predict (filled by the worker)
};

class DepthProvider {
 public:
  virtual ~DepthProvider() = default;
  // image: CV_8UC1 grey or CV_8UC3 (OpenCV's BGR order); frames in increasing t_ns.
  // Throws std::runtime_error (naming the provider and the frame) when it cannot produce a map
  // for a reason the caller should hear about; returns an empty map for a documented skip.
  virtual DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) = 0;
  // Short name for logs and tables ("onnx:model.onnx", "files:depth_stable", "sim:stable").
  virtual std::string name() const = 0;
  // Seconds from image capture to the map being usable, as offline runs simulate it in dataset
  // time (DepthWorker); the configuration may override it.
  virtual double latency_s() const = 0;
};

}  // namespace mdevio::depth
