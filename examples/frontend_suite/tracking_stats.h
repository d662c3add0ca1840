// Tracking statistics of the KLT tracker on simulated sequences (mdevio::simulator), shared by
// tests/frontend/test_tracker_on_simulator.cpp and examples/frontend_suite/frontend_suite_stats.cpp
// so that the numbers in docs/frontend.md come from one measurement.
//
// What is measured, per tracker configuration (a Variant):
// - tracking error: for every feature tracked from the previous frame, the distance between its
//   new pixel and the ground-truth projection of the scene point seen at its previous pixel
//   (previous pixel + true depth + true poses). An outlier is an error above 1 px.
// - features per frame, and the mean length of tracks (counted when they end or at the end).
// All variants are fed the same rendered frames in lockstep, so rendering (the cost) is paid once.
//
// Header-only; needs mdevio::frontend, mdevio::simulator and opencv_imgproc.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "camera_from_calibration.h"
#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/klt_tracker.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::examples {

// Which depth map a variant gives the tracker (for DIFT).
enum class DepthUse {
  kNone,
  kDiftLatest,     // the newest stable-network map usable at the frame's time (network latency)
  kDiftSameFrame,  // the frame's own map: a zero-latency network, for comparison
};

struct VariantSpec {
  std::string label;
  DepthUse depth = DepthUse::kNone;
  DiftVariant dift = DiftVariant::kInverse;
  bool equalize = true;  // CLAHE, on by default as in VINS-Mono
  // Start LK from the true camera rotation between frames, standing in for the gyro.
  bool predict_rotation = false;
  // Further changes to the tracker's default options (e.g. the corner floor), applied last.
  std::function<void(KltTrackerOptions*)> tweak = nullptr;
};

struct TrackingStats {
  std::string sequence;
  std::string variant;
  int frames = 0;
  double features_per_frame = 0;
  double mean_track_length = 0;  // of tracks that ended (or lived to the end)
  int checked = 0;               // feature observations with a ground-truth check
  double median_px = NAN, p95_px = NAN;
  double outlier_fraction = NAN;  // error > 1 px
};

// The q-quantile by rank (no interpolation); NaN for no samples.
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// Ground-truth z-depth at a pixel, bilinear; NaN near depth edges or sky (0), where the scene
// point behind the pixel is ambiguous and the check would measure the edge, not the tracker.
inline double GroundTruthDepthAt(const cv::Mat& depth_m, const Eigen::Vector2d& p) {
  const int u0 = static_cast<int>(std::floor(p.x())), v0 = static_cast<int>(std::floor(p.y()));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= depth_m.cols || v0 + 1 >= depth_m.rows) return NAN;
  const float a = depth_m.at<float>(v0, u0), b = depth_m.at<float>(v0, u0 + 1);
  const float c = depth_m.at<float>(v0 + 1, u0), d = depth_m.at<float>(v0 + 1, u0 + 1);
  const float lo = std::min({a, b, c, d}), hi = std::max({a, b, c, d});
  if (!(lo > 0.0f) || hi > 1.02f * lo) return NAN;
  const double fu = p.x() - u0, fv = p.y() - v0;
  return (1 - fv) * ((1 - fu) * a + fu * b) + fv * ((1 - fu) * c + fu * d);
}

// One tracker configuration fed frame by frame, accumulating its statistics.
class Variant {
 public:
  Variant(VariantSpec spec, std::shared_ptr<const CameraModel> camera)
      : spec_(std::move(spec)), camera_(std::move(camera)), tracker_(Options(spec_), camera_) {}

  // prev: the previous frame (nullptr for the first). latest / same: see DepthUse.
  void Feed(const sim::SimFrame& frame, const sim::SimFrame* prev, const cv::Mat& latest,
            const cv::Mat& same) {
    const cv::Mat depth = spec_.depth == DepthUse::kDiftLatest      ? latest
                          : spec_.depth == DepthUse::kDiftSameFrame ? same
                                                                    : cv::Mat();
    const FeatureFrame& f =
        spec_.predict_rotation && prev != nullptr
            ? tracker_.TrackFrame(frame.t_ns, frame.image,
                                  Eigen::Matrix3d(prev->T_w_c.rotation().transpose() * frame.T_w_c.rotation()),
                                  depth)
            : tracker_.TrackFrame(frame.t_ns, frame.image, depth);
    n_features_ += static_cast<double>(f.features.size());
    std::map<std::int64_t, int> now_length;
    std::map<std::int64_t, Eigen::Vector2d> now_px;
    for (const TrackedFeature& x : f.features) {
      now_length[x.id] = x.track_length;
      now_px[x.id] = x.pixel;
      if (x.track_length < 2 || prev == nullptr) continue;
      const double error_px = ErrorAgainstTruth(*prev, frame, prev_px_.at(x.id), x.pixel);
      if (std::isfinite(error_px)) errors_px_.push_back(error_px);
    }
    for (const auto& [id, length] : live_length_)
      if (!now_length.count(id)) ended_lengths_.push_back(length);
    live_length_.swap(now_length);
    prev_px_.swap(now_px);
    ++frames_;
  }

  // Closes the tracks still alive; call once, after the last frame.
  TrackingStats Finish(const std::string& sequence) {
    for (const auto& [id, length] : live_length_) ended_lengths_.push_back(length);
    live_length_.clear();
    TrackingStats st;
    st.sequence = sequence;
    st.variant = spec_.label;
    st.frames = frames_;
    st.features_per_frame = n_features_ / std::max(frames_, 1);
    double sum = 0;
    for (double l : ended_lengths_) sum += l;
    st.mean_track_length = ended_lengths_.empty() ? 0.0 : sum / static_cast<double>(ended_lengths_.size());
    st.checked = static_cast<int>(errors_px_.size());
    st.median_px = Quantile(errors_px_, 0.5);
    st.p95_px = Quantile(errors_px_, 0.95);
    st.outlier_fraction =
        errors_px_.empty()
            ? NAN
            : static_cast<double>(std::count_if(errors_px_.begin(), errors_px_.end(), [](double e) { return e > 1.0; })) /
                  static_cast<double>(errors_px_.size());
    return st;
  }

  const VariantSpec& spec() const { return spec_; }

 private:
  static KltTrackerOptions Options(const VariantSpec& spec) {
    KltTrackerOptions o;
    o.equalize = spec.equalize;
    o.dift.enabled = spec.depth != DepthUse::kNone;
    o.dift.variant = spec.dift;
    if (spec.tweak) spec.tweak(&o);
    return o;
  }

  // Where the scene point seen at prev_px really projects in `cur`, against where it was tracked;
  // NaN when that cannot be told (ambiguous depth, behind the camera, outside the image).
  double ErrorAgainstTruth(const sim::SimFrame& prev, const sim::SimFrame& cur, const Eigen::Vector2d& prev_px,
                           const Eigen::Vector2d& tracked_px) const {
    const double z = GroundTruthDepthAt(prev.depth_m, prev_px);
    Eigen::Vector2d xy;
    if (!std::isfinite(z) || !camera_->LiftToPlane(prev_px, &xy)) return NAN;
    const Eigen::Vector3d p_prev(z * xy.x(), z * xy.y(), z);
    const Eigen::Vector3d p_cur = cur.T_w_c.inverse() * (prev.T_w_c * p_prev);
    Eigen::Vector2d expected_px;
    if (!camera_->Project(p_cur, &expected_px)) return NAN;
    return (tracked_px - expected_px).norm();
  }

  VariantSpec spec_;
  std::shared_ptr<const CameraModel> camera_;
  KltTracker tracker_;
  std::map<std::int64_t, int> live_length_;
  std::map<std::int64_t, Eigen::Vector2d> prev_px_;
  std::vector<double> errors_px_, ended_lengths_;
  double n_features_ = 0;
  int frames_ = 0;
};

struct SequenceResult {
  std::vector<TrackingStats> stats;  // one per VariantSpec, in order
  bool has_networks = false;  // false: the DIFT variants saw no map and tracked the plain image
};

// Called after each frame with (frames done, frames in the sequence).
using ProgressFn = std::function<void(std::size_t, std::size_t)>;

// Renders the named suite sequence once and feeds every variant in lockstep. Throws what
// sim::MakeSuiteScenario throws (unknown name; euroc_mav without its trajectory file).
inline SequenceResult RunSuiteSequence(const std::string& name, const sim::SuiteOptions& suite_options,
                                       const std::vector<VariantSpec>& specs, const ProgressFn& progress = {}) {
  sim::SimulatedSequence seq(sim::MakeSuiteScenario(name, suite_options));
  SequenceResult result;
  result.has_networks = seq.has_networks();
  const auto camera =
      std::shared_ptr<const CameraModel>(CreateCameraModel(CameraConfigFromCalibration(seq.camera_calibration(), "simulator:" + name)));
  std::vector<std::unique_ptr<Variant>> variants;
  for (const VariantSpec& s : specs) variants.push_back(std::make_unique<Variant>(s, camera));
  double latency_s = 0.0;
  for (const sim::NetworkInfo& n : seq.networks())
    if (n.name.find("stable") != std::string::npos) latency_s = n.latency_s;

  sim::SimFrame frame, prev;
  bool have_prev = false;
  // Maps computed but not yet usable, with the time each becomes usable (t_k + latency): the
  // depth worker's contract, so the "latest" variants see what a real pipeline would.
  std::vector<std::pair<double, cv::Mat>> pending;
  cv::Mat latest;
  std::size_t done = 0;
  while (seq.Next(&frame)) {
    if (!frame.stable_inv_depth.empty()) pending.emplace_back(frame.t_s + latency_s, frame.stable_inv_depth);
    while (!pending.empty() && pending.front().first <= frame.t_s + 1e-9) {
      latest = pending.front().second;
      pending.erase(pending.begin());
    }
    for (auto& v : variants) v->Feed(frame, have_prev ? &prev : nullptr, latest, frame.stable_inv_depth);
    prev = frame;
    have_prev = true;
    if (progress) progress(++done, seq.num_frames());
  }
  for (auto& v : variants) result.stats.push_back(v->Finish(name));
  return result;
}

}  // namespace mdevio::examples
