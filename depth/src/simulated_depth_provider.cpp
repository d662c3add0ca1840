#include "mdevio/depth/simulated_depth_provider.h"

#include <stdexcept>
#include <string>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace mdevio::depth {

SimulatedDepthProvider::SimulatedDepthProvider(const sim::DepthNetworkModel& model,
                                               uint64_t seed,
                                               GroundTruthDepth ground_truth_depth)
    : network_(model, seed),  // validates the model
      ground_truth_depth_(std::move(ground_truth_depth)),
      name_("sim:" + model.name) {
  if (!ground_truth_depth_)
    throw std::invalid_argument(name_ + ": ground_truth_depth callback is empty");
}

DepthPrediction SimulatedDepthProvider::Predict(const cv::Mat& image, int64_t t_ns) {
  const std::string frame = " (frame t_ns " + std::to_string(t_ns) + ")";
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3))
    throw std::invalid_argument(name_ + ": image must be a non-empty CV_8UC1 or CV_8UC3" + frame);
  const cv::Mat depth_m = ground_truth_depth_(t_ns);
  if (depth_m.empty())
    throw std::runtime_error(name_ + ": the ground-truth depth callback returned an empty map" +
                             frame);
  if (depth_m.type() != CV_32FC1)
    throw std::runtime_error(name_ + ": the ground-truth depth must be CV_32FC1, got type " +
                             std::to_string(depth_m.type()) + frame);
  if (depth_m.size() != image.size())
    throw std::runtime_error(name_ + ": ground-truth depth is " + std::to_string(depth_m.cols) +
                             "x" + std::to_string(depth_m.rows) + ", the image " +
                             std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                             frame);
  const cv::Mat* grey = &image;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey_, cv::COLOR_BGR2GRAY);
    grey = &grey_;
  }
  DepthPrediction p;
  p.t_ns = t_ns;
  p.kind = DepthKind::kInverse;
  p.map = network_.Predict(depth_m, *grey);
  return p;
}

}  // namespace mdevio::depth
