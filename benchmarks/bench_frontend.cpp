// Frontend cost per frame at EuRoC size (752x480) with 150 features: the KLT tracker as VINS-Mono
// runs it (CLAHE on), without CLAHE, with DIFT, and the DIFT composition alone. The image
// sequence is a smooth texture moving on a closed loop, so tracking never restarts and every
// iteration is a steady-state frame. OpenCV is held to one thread: the per-core figure.
// BM_TrackFrame_LowTexture: a mostly blank wall with sensor noise (see GetLowTextureSequence),
// where the tracker stays below max_features and the absolute corner floor does the work.
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/dift.h"
#include "mdevio/frontend/klt_tracker.h"

namespace {

constexpr int kW = 752, kH = 480, kFrames = 60;

cv::Mat Texture(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(size, CV_32FC1, cv::Scalar(0));
  for (int scale : {1, 3, 9, 27}) {
    cv::Mat small(size.height / scale, size.width / scale, CV_32FC1), up;
    rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::resize(small, up, size, 0, 0, cv::INTER_CUBIC);
    acc += up;
  }
  cv::GaussianBlur(acc, acc, cv::Size(0, 0), 1.5);
  cv::normalize(acc, acc, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  acc.convertTo(out, CV_8UC1);
  return out;
}

struct Sequence {
  std::vector<cv::Mat> images, depths;  // CV_8UC1, CV_32FC1 inverse depth
};

// 60 frames on a circle of radius 20 px: ~2 px per frame, frame 59 -> frame 0 continues smoothly.
const Sequence& GetSequence() {
  static const Sequence seq = [] {
    Sequence s;
    const cv::Mat tex = Texture(cv::Size(kW + 100, kH + 100), 1);
    const cv::Mat dtex = Texture(cv::Size(kW + 100, kH + 100), 2);
    for (int k = 0; k < kFrames; ++k) {
      const double a = 2.0 * M_PI * k / kFrames;
      const cv::Matx23d M(1, 0, 50 + 20 * std::cos(a), 0, 1, 50 + 20 * std::sin(a));
      cv::Mat img, d8, d;
      cv::warpAffine(tex, img, M, cv::Size(kW, kH), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
      cv::warpAffine(dtex, d8, M, cv::Size(kW, kH), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
      d8.convertTo(d, CV_32FC1, 1.0 / 255.0, 0.1);
      s.images.push_back(img);
      s.depths.push_back(d);
    }
    return s;
  }();
  return seq;
}

// Low texture (what lowtex_corridor / blank_walls stress): a blank wall with a slow shading
// ramp and four small posters, on the same 60-frame circle, with fresh sensor noise (sigma 2
// grey levels) every frame. The tracker never reaches max_features here, so the detector runs
// over the whole image every frame and the absolute corner floor rejects thousands of noise
// maxima.
const std::vector<cv::Mat>& GetLowTextureSequence() {
  static const std::vector<cv::Mat> seq = [] {
    const cv::Size big(kW + 100, kH + 100);
    cv::Mat wall(big, CV_32FC1);
    for (int y = 0; y < big.height; ++y) {
      for (int x = 0; x < big.width; ++x) wall.at<float>(y, x) = 110.0f + 30.0f * x / big.width + 10.0f * y / big.height;
    }
    const cv::Mat tex = Texture(big, 3);
    for (const cv::Rect r : {cv::Rect(120, 100, 90, 120), cv::Rect(500, 80, 110, 80), cv::Rect(300, 350, 80, 80),
                             cv::Rect(650, 400, 70, 100)}) {
      tex(r).convertTo(wall(r), CV_32FC1);
    }
    std::vector<cv::Mat> s;
    cv::RNG rng(4);
    for (int k = 0; k < kFrames; ++k) {
      const double a = 2.0 * M_PI * k / kFrames;
      const cv::Matx23d M(1, 0, 50 + 20 * std::cos(a), 0, 1, 50 + 20 * std::sin(a));
      cv::Mat img, noise(kH, kW, CV_32FC1), out;
      cv::warpAffine(wall, img, M, cv::Size(kW, kH), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
      img += noise;
      img.convertTo(out, CV_8UC1);
      s.push_back(out);
    }
    return s;
  }();
  return seq;
}

std::shared_ptr<const mdevio::CameraModel> EurocCamera() {
  mdevio::CameraConfig c;
  c.model = "radtan";
  c.width = kW;
  c.height = kH;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return mdevio::CreateCameraModel(c);
}

void RunTracker(benchmark::State& state, mdevio::KltTrackerOptions options, bool with_depth,
                bool low_texture = false) {
  cv::setNumThreads(1);
  Sequence low;
  if (low_texture) low.images = GetLowTextureSequence();
  const Sequence& seq = low_texture ? low : GetSequence();
  mdevio::KltTracker tracker(options, EurocCamera());
  std::int64_t t_ns = 0, k = 0;
  double features = 0.0, tracked = 0.0;
  mdevio::KltStageTimes sum;
  // Warm up: reach the steady state (full feature set, long tracks).
  for (; k < kFrames; ++k) {
    t_ns += 50'000'000;
    tracker.TrackFrame(t_ns, seq.images[k % kFrames], with_depth ? seq.depths[k % kFrames] : cv::Mat());
  }
  for (auto _ : state) {
    t_ns += 50'000'000;
    const mdevio::FeatureFrame& f =
        tracker.TrackFrame(t_ns, seq.images[k % kFrames], with_depth ? seq.depths[k % kFrames] : cv::Mat());
    benchmark::DoNotOptimize(f.features.data());
    features += f.features.size();
    for (const auto& x : f.features) tracked += x.track_length > 1;
    const mdevio::KltStageTimes& t = tracker.last_stage_times();
    sum.prepare_ms += t.prepare_ms;
    sum.pyramid_ms += t.pyramid_ms;
    sum.lk_ms += t.lk_ms;
    sum.ransac_ms += t.ransac_ms;
    sum.detect_ms += t.detect_ms;
    sum.output_ms += t.output_ms;
    ++k;
  }
  state.counters["features"] = benchmark::Counter(features, benchmark::Counter::kAvgIterations);
  state.counters["tracked"] = benchmark::Counter(tracked, benchmark::Counter::kAvgIterations);
  // Per-stage wall time, ms per frame (inflated like "Time" when the machine is loaded).
  const auto avg = benchmark::Counter::kAvgIterations;
  state.counters["prep_ms"] = benchmark::Counter(sum.prepare_ms, avg);
  state.counters["pyr_ms"] = benchmark::Counter(sum.pyramid_ms, avg);
  state.counters["lk_ms"] = benchmark::Counter(sum.lk_ms, avg);
  state.counters["ransac_ms"] = benchmark::Counter(sum.ransac_ms, avg);
  state.counters["detect_ms"] = benchmark::Counter(sum.detect_ms, avg);
  state.counters["out_ms"] = benchmark::Counter(sum.output_ms, avg);
}

void BM_TrackFrame_Baseline(benchmark::State& state) {
  RunTracker(state, mdevio::KltTrackerOptions{}, false);
}
void BM_TrackFrame_LowTexture(benchmark::State& state) {
  RunTracker(state, mdevio::KltTrackerOptions{}, false, true);
}
void BM_TrackFrame_BaselineNoClahe(benchmark::State& state) {
  mdevio::KltTrackerOptions o;
  o.equalize = false;
  RunTracker(state, o, false);
}
void BM_TrackFrame_BaselineDepthSampling(benchmark::State& state) {
  RunTracker(state, mdevio::KltTrackerOptions{}, true);
}
void BM_TrackFrame_InverseDift(benchmark::State& state) {
  mdevio::KltTrackerOptions o;
  o.dift.enabled = true;
  RunTracker(state, o, true);
}
void BM_TrackFrame_MetricDift(benchmark::State& state) {
  mdevio::KltTrackerOptions o;
  o.dift.enabled = true;
  o.dift.variant = mdevio::DiftVariant::kMetric;
  RunTracker(state, o, true);
}

void BM_DiftCompose(benchmark::State& state) {
  cv::setNumThreads(1);
  const Sequence& seq = GetSequence();
  mdevio::DiftOptions o;
  o.enabled = true;
  o.variant = state.range(0) == 0 ? mdevio::DiftVariant::kInverse : mdevio::DiftVariant::kMetric;
  mdevio::DiftComposer composer(o);
  cv::Mat out;
  int k = 0;
  for (auto _ : state) {
    composer.Compose(seq.images[k % kFrames], seq.depths[k % kFrames], mdevio::DepthKind::kInverse, &out);
    benchmark::DoNotOptimize(out.data);
    ++k;
  }
}

BENCHMARK(BM_TrackFrame_Baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrame_LowTexture)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrame_BaselineNoClahe)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrame_BaselineDepthSampling)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrame_InverseDift)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrame_MetricDift)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DiftCompose)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
