// The simulator's depth networks (stable VDA-like, flicker DAAC-like) behind the provider
// interface, so a simulated run drives the same worker and estimator code as a real network.
//
// The network needs the frame's metric ground-truth depth, which only the application that
// renders the frame has; it hands it over through a callback asked once per Predict with the
// frame's stamp. Output: relative inverse depth (kInverse) with the model's unknown per-frame
// scale and shift (simulated_depth_network.h). latency_s() is the model's (44 ms stable, 12 ms
// flicker); the worker applies it, this class does not wait.
//
// Example:
//   auto provider = std::make_unique<SimulatedDepthProvider>(
//       sim::StableModel(), /*seed=*/7, [&](int64_t t_ns) { return renderer.DepthAt(t_ns); });
//
// Thread safety: stateful (the network's AR(1) error state); one thread, frames in order. The
// callback runs on the thread calling Predict (the worker's) and must be safe to call there.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/depth/depth_provider.h"
#include "mdevio/simulator/simulated_depth_network.h"

namespace mdevio::depth {

class SimulatedDepthProvider : public DepthProvider {
 public:
  // Returns the CV_32F metric z-depth of the frame at t_ns, the image's size (0 or non-finite =
  // no hit).
  using GroundTruthDepth = std::function<cv::Mat(int64_t t_ns)>;

  // Throws std::invalid_argument for an invalid model or an empty callback.
  SimulatedDepthProvider(const sim::DepthNetworkModel& model, uint64_t seed,
                         GroundTruthDepth ground_truth_depth);

  // image: CV_8UC1 or CV_8UC3 (BGR, converted to grey as the network wants). Throws
  // std::runtime_error naming the provider and the frame when the callback gives an empty map,
  // one of another size than the image, or another type than CV_32FC1.
  DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override;
  std::string name() const override { return name_; }  // "sim:" + model.name
  double latency_s() const override { return network_.model().latency_s; }

  const sim::SimulatedDepthNetwork& network() const { return network_; }

 private:
  sim::SimulatedDepthNetwork network_;
  GroundTruthDepth ground_truth_depth_;
  std::string name_;
  cv::Mat grey_;  // reused conversion buffer
};

}  // namespace mdevio::depth
