// The KLT tracker on the simulator's sequences (mdevio::simulator): tracking error against the
// ground-truth projection of the same scene point, outlier fraction after RANSAC, features per
// frame and track lengths on rich and low texture, and what DIFT with the simulated stable
// network changes on low texture. Short prefixes of the sequences keep the run to seconds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "mdevio/frontend/klt_tracker.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio {
namespace {

enum class DepthUse { kNone, kDiftLatest, kDiftSameFrame };

struct Stats {
  std::string name;
  int frames = 0;
  double features_per_frame = 0;
  double mean_track_length = 0;  // of tracks that ended (or lived to the end)
  int tracked = 0;               // feature observations with a ground-truth check
  double median_px = NAN, p95_px = NAN, outlier_fraction = NAN;  // outlier: error > 1 px
  bool has_networks = false;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

// Ground-truth z-depth at a pixel, bilinear; NaN near depth edges or sky, where it is ambiguous.
double DepthAt(const cv::Mat& depth_m, const Eigen::Vector2d& p) {
  const int u0 = static_cast<int>(std::floor(p.x())), v0 = static_cast<int>(std::floor(p.y()));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= depth_m.cols || v0 + 1 >= depth_m.rows) return NAN;
  const float a = depth_m.at<float>(v0, u0), b = depth_m.at<float>(v0, u0 + 1);
  const float c = depth_m.at<float>(v0 + 1, u0), d = depth_m.at<float>(v0 + 1, u0 + 1);
  const float lo = std::min({a, b, c, d}), hi = std::max({a, b, c, d});
  if (!(lo > 0.0f) || hi > 1.02f * lo) return NAN;
  const double fu = p.x() - u0, fv = p.y() - v0;
  return (1 - fv) * ((1 - fu) * a + fu * b) + fv * ((1 - fu) * c + fu * d);
}

CameraConfig ToCameraConfig(const datasets::CameraCalibration& cal, const std::string& name) {
  CameraConfig cc;
  cc.model = cal.distortion_model == "none" ? "pinhole" : cal.distortion_model;
  cc.width = cal.width;
  cc.height = cal.height;
  cc.fx = cal.fx;
  cc.fy = cal.fy;
  cc.cx = cal.cx;
  cc.cy = cal.cy;
  if (cal.distortion_model != "none") cc.distortion = cal.distortion;
  cc.source = "simulator:" + name;
  return cc;
}

// One tracker configuration fed frame by frame, with its statistics.
class Variant {
 public:
  Variant(std::string label, DepthUse use, DiftVariant dift_variant, bool equalize,
          std::shared_ptr<const CameraModel> camera)
      : label_(std::move(label)), use_(use), camera_(camera),
        tracker_(Options(use, dift_variant, equalize), camera) {}

  // latest: the newest map usable at this frame's time (depth worker contract); same: this
  // frame's own map (a zero-latency network, for comparison).
  void Feed(const sim::SimFrame& frame, const sim::SimFrame* prev, const cv::Mat& latest, const cv::Mat& same) {
    const cv::Mat& depth = use_ == DepthUse::kNone ? cv::Mat() : use_ == DepthUse::kDiftLatest ? latest : same;
    const FeatureFrame& f = tracker_.TrackFrame(frame.t_ns, frame.image, depth);
    n_features_ += f.features.size();
    std::map<std::int64_t, int> now;
    std::map<std::int64_t, Eigen::Vector2d> now_px;
    const CameraConfig& cc = camera_->config();
    for (const TrackedFeature& x : f.features) {
      now[x.id] = x.track_length;
      now_px[x.id] = x.pixel;
      if (x.track_length < 2 || prev == nullptr) continue;
      // Where the scene point seen at the previous pixel really projects now.
      const Eigen::Vector2d p = prev_px_.at(x.id);
      const double z = DepthAt(prev->depth_m, p);
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d X_prev(z * (p.x() - cc.cx) / cc.fx, z * (p.y() - cc.cy) / cc.fy, z);
      const Eigen::Vector3d X_cur = frame.T_w_c.inverse() * (prev->T_w_c * X_prev);
      Eigen::Vector2d expected;
      if (!camera_->Project(X_cur, &expected)) continue;
      err_.push_back((x.pixel - expected).norm());
    }
    for (const auto& [id, len] : live_)
      if (!now.count(id)) ended_lengths_.push_back(len);
    live_.swap(now);
    prev_px_.swap(now_px);
    ++frames_;
  }

  Stats Finish(const std::string& name) {
    for (const auto& [id, len] : live_) ended_lengths_.push_back(len);
    live_.clear();
    Stats st;
    st.name = name;
    st.frames = frames_;
    st.features_per_frame = n_features_ / std::max(frames_, 1);
    double sum = 0;
    for (double l : ended_lengths_) sum += l;
    st.mean_track_length = ended_lengths_.empty() ? 0.0 : sum / ended_lengths_.size();
    st.tracked = static_cast<int>(err_.size());
    st.median_px = Quantile(err_, 0.5);
    st.p95_px = Quantile(err_, 0.95);
    st.outlier_fraction = err_.empty() ? NAN
                                       : std::count_if(err_.begin(), err_.end(), [](double e) { return e > 1.0; }) /
                                             static_cast<double>(err_.size());
    return st;
  }
  const std::string& label() const { return label_; }

 private:
  static KltTrackerOptions Options(DepthUse use, DiftVariant v, bool equalize) {
    KltTrackerOptions o;
    o.equalize = equalize;
    o.dift.enabled = use != DepthUse::kNone;
    o.dift.variant = v;
    return o;
  }
  std::string label_;
  DepthUse use_;
  std::shared_ptr<const CameraModel> camera_;
  KltTracker tracker_;
  std::map<std::int64_t, int> live_;
  std::map<std::int64_t, Eigen::Vector2d> prev_px_;
  std::vector<double> err_, ended_lengths_;
  double n_features_ = 0;
  int frames_ = 0;
};

struct VariantSpec {
  std::string label;
  DepthUse use;
  DiftVariant variant;
  bool equalize = true;  // CLAHE, on by default as in VINS-Mono
};

// Renders the sequence once and feeds every variant in lockstep.
std::vector<Stats> RunSequence(const std::string& name, double duration_s,
                               const std::vector<VariantSpec>& specs, bool* has_networks) {
  sim::SuiteOptions so;
  so.duration_s = duration_s;
  so.shared_data_dir = MDEVIO_SHARED_DATA;
  sim::SimulatedSequence seq(sim::MakeSuiteScenario(name, so));
  *has_networks = seq.has_networks();
  auto camera = std::shared_ptr<const CameraModel>(CreateCameraModel(ToCameraConfig(seq.camera_calibration(), name)));
  std::vector<std::unique_ptr<Variant>> variants;
  for (const VariantSpec& v : specs)
    variants.push_back(std::make_unique<Variant>(v.label, v.use, v.variant, v.equalize, camera));
  double latency_s = 0.0;
  for (const auto& n : seq.networks())
    if (n.name.find("stable") != std::string::npos) latency_s = n.latency_s;

  sim::SimFrame frame, prev;
  bool have_prev = false;
  // Maps delivered but not yet superseded, with the time each becomes usable (t_k + latency).
  std::vector<std::pair<double, cv::Mat>> pending;
  cv::Mat latest;
  while (seq.Next(&frame)) {
    if (!frame.stable_inv_depth.empty()) pending.emplace_back(frame.t_s + latency_s, frame.stable_inv_depth);
    while (!pending.empty() && pending.front().first <= frame.t_s + 1e-9) {
      latest = pending.front().second;
      pending.erase(pending.begin());
    }
    for (auto& v : variants) v->Feed(frame, have_prev ? &prev : nullptr, latest, frame.stable_inv_depth);
    prev = frame;
    have_prev = true;
  }
  std::vector<Stats> out;
  for (auto& v : variants) out.push_back(v->Finish(name));
  return out;
}

void Print(const Stats& s, const std::string& variant) {
  std::cout << "[measured] " << std::left << std::setw(16) << s.name << std::setw(26) << variant
            << std::right << std::fixed << std::setprecision(3) << " frames " << s.frames
            << "  features/frame " << std::setprecision(1) << s.features_per_frame
            << "  mean track length " << s.mean_track_length << "  checked " << s.tracked
            << std::setprecision(3) << "  median " << s.median_px << " px  p95 " << s.p95_px
            << " px  outliers(>1px) " << 100.0 * s.outlier_fraction << "%\n";
}

constexpr double kSeconds = 3.0;  // 61 frames at 20 Hz

TEST(TrackerOnSimulator, RichVsLowTextureAccuracyTrackLengthsAndDift) {
  bool rich_networks = false, low_networks = false;
  const Stats rich = RunSequence("rich_handheld", kSeconds, {{"baseline", DepthUse::kNone, DiftVariant::kInverse}},
                                 &rich_networks)[0];
  Print(rich, "baseline");
  ASSERT_GE(rich.frames, 55);
  EXPECT_GE(rich.tracked, 50 * rich.frames);
  EXPECT_LT(rich.median_px, 0.5);
  EXPECT_LT(rich.p95_px, 2.0);
  EXPECT_LT(rich.outlier_fraction, 0.05);
  EXPECT_GE(rich.features_per_frame, 120.0);

  const std::vector<Stats> low = RunSequence(
      "lowtex_corridor", kSeconds,
      {{"baseline", DepthUse::kNone, DiftVariant::kInverse},
       {"Inverse DIFT (latest map)", DepthUse::kDiftLatest, DiftVariant::kInverse},
       {"Inverse DIFT (same frame)", DepthUse::kDiftSameFrame, DiftVariant::kInverse},
       {"Metric DIFT (latest map)", DepthUse::kDiftLatest, DiftVariant::kMetric},
       {"baseline, CLAHE off", DepthUse::kNone, DiftVariant::kInverse, false},
       {"Inverse DIFT, CLAHE off", DepthUse::kDiftLatest, DiftVariant::kInverse, false}},
      &low_networks);
  Print(low[0], "baseline");
  // Low texture: corners on faint structure and noise, which do not last.
  EXPECT_LT(low[0].mean_track_length, 0.5 * rich.mean_track_length);
  EXPECT_GT(low[0].outlier_fraction, rich.outlier_fraction);
  if (!low_networks) GTEST_SKIP() << "simulator built without simulated_depth_network: no DIFT";
  const char* labels[] = {"baseline", "Inverse DIFT (latest map)", "Inverse DIFT (same frame)",
                          "Metric DIFT (latest map)", "baseline, CLAHE off", "Inverse DIFT, CLAHE off"};
  for (std::size_t i = 1; i < low.size(); ++i) Print(low[i], labels[i]);
  // Measured, not assumed: the numbers are printed (docs/frontend.md); DIFT must keep tracking.
  for (std::size_t i = 1; i < low.size(); ++i) {
    EXPECT_GT(low[i].features_per_frame, 0.5 * low[0].features_per_frame);
    EXPECT_LT(low[i].median_px, 1.0);
  }
}

}  // namespace
}  // namespace mdevio
