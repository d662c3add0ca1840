// Tests of the simulated depth networks against ground truth made inside the test: a room of
// planes (floor, back wall, side wall, a box, a column) seen by a pinhole camera, with sky.
// The bands asserted here are the ones stated in docs/simulated_depth_networks.md.
#include "mdevio/simulator/simulated_depth_network.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace mdevio::sim {
namespace {

struct Scene {
  cv::Mat depth_m;  // CV_32F, 0 or NaN for sky
  cv::Mat image;    // CV_8U
  cv::Mat hit;      // CV_8U mask, 255 where depth is a hit
};

// Pinhole camera (f = 0.6 w) 1.2 m above a floor, looking along +z at a wall 9 m away.
Scene MakeScene(int w, int h) {
  Scene s;
  s.depth_m.create(h, w, CV_32F);
  s.hit = cv::Mat::zeros(h, w, CV_8U);
  const double f = 0.6 * w, cx = 0.5 * w, cy = 0.5 * h;
  const double kFloorY = 1.2, kTopY = -2.0, kBackZ = 9.0, kRightX = 2.0;
  cv::Mat surface(h, w, CV_8U);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const double dx = (u + 0.5 - cx) / f, dy = (v + 0.5 - cy) / f;
      double best = std::numeric_limits<double>::infinity();
      int id = 0;
      auto consider = [&](double z, int sid) {
        if (z > 0 && z < best) best = z, id = sid;
      };
      auto in = [](double a, double lo, double hi) { return a >= lo && a <= hi; };
      if (dy > 0) {  // floor
        const double z = kFloorY / dy;
        if (z <= kBackZ && dx * z <= kRightX) consider(z, 1);
      }
      if (dx * kBackZ <= kRightX && in(dy * kBackZ, kTopY, kFloorY)) consider(kBackZ, 2);
      if (dx > 0) {  // right wall
        const double z = kRightX / dx;
        if (z <= kBackZ && in(dy * z, kTopY, kFloorY)) consider(z, 3);
      }
      if (in(dx * 2.5, -1.2, -0.2) && in(dy * 2.5, 0.2, kFloorY)) consider(2.5, 4);  // box
      if (in(dx * 4.5, 0.3, 0.7) && in(dy * 4.5, -1.5, kFloorY)) consider(4.5, 5);   // column
      surface.at<uint8_t>(v, u) = static_cast<uint8_t>(id);
      if (id == 0) {
        s.depth_m.at<float>(v, u) = u < w / 2 ? 0.f : std::numeric_limits<float>::quiet_NaN();
      } else {
        s.depth_m.at<float>(v, u) = static_cast<float>(best);
        s.hit.at<uint8_t>(v, u) = 255;
      }
    }
  }
  // Texture: smooth random blotches plus stripes, a different brightness per surface.
  cv::RNG rng(12345);
  cv::Mat blotch(h / 8 + 1, w / 8 + 1, CV_32F);
  rng.fill(blotch, cv::RNG::UNIFORM, -40.0, 40.0);
  cv::resize(blotch, blotch, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  s.image.create(h, w, CV_8U);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int id = surface.at<uint8_t>(v, u);
      double g = 220.0;  // sky
      if (id > 0) {
        g = 60.0 + 25.0 * id + blotch.at<float>(v, u) +
            25.0 * std::sin(0.35 * u + 1.3 * id) * std::sin(0.27 * v);
      }
      s.image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(g);
    }
  }
  return s;
}

struct Affine {
  double a = 0, b = 0;
};

// Least squares pred ~ a * inv_true + b over hit pixels.
Affine FitAffine(const cv::Mat& pred, const Scene& s) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int r = 0; r < pred.rows; ++r) {
    for (int c = 0; c < pred.cols; ++c) {
      if (!s.hit.at<uint8_t>(r, c)) continue;
      const double x = 1.0 / s.depth_m.at<float>(r, c), y = pred.at<float>(r, c);
      n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
  }
  Affine f;
  f.a = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  f.b = (sy - f.a * sx) / n;
  return f;
}

// Prediction mapped back to metric inverse depth with a fit (its own, or a shared one).
cv::Mat Aligned(const cv::Mat& pred, const Affine& f) {
  cv::Mat out = (pred - f.b) / f.a;
  return out;
}

std::vector<double> RelativeErrors(const cv::Mat& aligned, const Scene& s) {
  std::vector<double> e;
  for (int r = 0; r < aligned.rows; ++r) {
    for (int c = 0; c < aligned.cols; ++c) {
      if (!s.hit.at<uint8_t>(r, c)) continue;
      const double inv = 1.0 / s.depth_m.at<float>(r, c);
      e.push_back(std::abs(aligned.at<float>(r, c) - inv) / inv);
    }
  }
  return e;
}

double Quantile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Median over hit pixels of |a1 - a0| / inv_true: frame-to-frame change of aligned predictions.
double MedianRelativeChange(const cv::Mat& a0, const cv::Mat& a1, const Scene& s) {
  std::vector<double> d;
  for (int r = 0; r < a0.rows; ++r) {
    for (int c = 0; c < a0.cols; ++c) {
      if (!s.hit.at<uint8_t>(r, c)) continue;
      const double inv = 1.0 / s.depth_m.at<float>(r, c);
      d.push_back(std::abs(a1.at<float>(r, c) - a0.at<float>(r, c)) / inv);
    }
  }
  return Quantile(d, 0.5);
}

// Mean over consecutive pairs of MedianRelativeChange, on a static scene.
double MeanFrameToFrameChange(const DepthNetworkModel& model, uint64_t seed, const Scene& s,
                              int frames) {
  SimulatedDepthNetwork net(model, seed);
  cv::Mat prev;
  double sum = 0;
  for (int k = 0; k < frames; ++k) {
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    const cv::Mat aligned = Aligned(pred, FitAffine(pred, s));
    if (k > 0) sum += MedianRelativeChange(prev, aligned, s);
    prev = aligned;
  }
  return sum / (frames - 1);
}

DepthNetworkModel ErrorFree() {
  DepthNetworkModel m = StableModel();
  m.distortion_sigma = 0;
  m.edge_dilation_px = 0;
  m.edge_blur_sigma_px = 0;
  m.texture_copy_gain = 0;
  m.gamma_sigma = 0;
  m.pixel_noise_sigma = 0;
  return m;
}

TEST(SimulatedDepthNetwork, ShippedModelsHaveThePaperLatenciesAndAreValid) {
  const DepthNetworkModel stable = StableModel(), flicker = FlickerModel();
  EXPECT_EQ(stable.temporal, DepthNetworkModel::Temporal::kStable);
  EXPECT_EQ(flicker.temporal, DepthNetworkModel::Temporal::kFlicker);
  EXPECT_DOUBLE_EQ(stable.latency_s, 0.044);
  EXPECT_DOUBLE_EQ(flicker.latency_s, 0.012);
  EXPECT_NO_THROW(ValidateDepthNetworkModel(stable));
  EXPECT_NO_THROW(ValidateDepthNetworkModel(flicker));
  SimulatedDepthNetwork net(flicker, 3);
  EXPECT_EQ(net.model().name, flicker.name);
}

// With every error switched off, what remains is exactly the unknown affine map (s > 0, t).
TEST(SimulatedDepthNetwork, ErrorFreeModelIsExactlyAffineInInverseDepth) {
  const Scene s = MakeScene(320, 240);
  SimulatedDepthNetwork net(ErrorFree(), 9);
  for (int k = 0; k < 3; ++k) {
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    const Affine f = FitAffine(pred, s);
    EXPECT_GT(f.a, 0.0);
    const std::vector<double> e = RelativeErrors(Aligned(pred, f), s);
    EXPECT_LT(Quantile(e, 1.0), 1e-4) << "frame " << k;
  }
}

// The smooth distortion on its own is the 5-15% of DESIGN.md: RMS relative error after the
// affine fit, averaged over 8 seeds, in [5%, 15%].
TEST(SimulatedDepthNetwork, DistortionAloneIsFiveToFifteenPercent) {
  const Scene s = MakeScene(320, 240);
  for (const DepthNetworkModel& base : {StableModel(), FlickerModel()}) {
    DepthNetworkModel m = ErrorFree();
    m.distortion_sigma = base.distortion_sigma;
    m.distortion_grid_cols = base.distortion_grid_cols;
    m.distortion_grid_rows = base.distortion_grid_rows;
    double sum_rms = 0;
    for (uint64_t seed = 1; seed <= 8; ++seed) {
      SimulatedDepthNetwork net(m, seed);
      const cv::Mat pred = net.Predict(s.depth_m, s.image);
      const std::vector<double> e = RelativeErrors(Aligned(pred, FitAffine(pred, s)), s);
      double ss = 0;
      for (const double x : e) ss += x * x;
      sum_rms += std::sqrt(ss / e.size());
    }
    const double mean_rms = sum_rms / 8;
    std::printf("[ measured ] %s distortion only: RMS rel. error %.4f (mean of 8 seeds)\n",
                base.name.c_str(), mean_rms);
    // Measured 0.081 (stable) and 0.097 (flicker); seed offsets 1-20: 0.075-0.097, 0.090-0.118.
    EXPECT_GE(mean_rms, 0.05) << base.name;
    EXPECT_LE(mean_rms, 0.15) << base.name;
  }
}

// The headline property: affine-invariant, and after the best affine fit wrong by the documented
// amount (median relative error in [3%, 20%], 90th percentile below 40%).
TEST(SimulatedDepthNetwork, AffineFitGivesPositiveScaleAndDocumentedResidualBand) {
  const Scene s = MakeScene(320, 240);
  for (const DepthNetworkModel& model : {StableModel(), FlickerModel()}) {
    double sum_median = 0, sum_p90 = 0;
    int count = 0;
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      SimulatedDepthNetwork net(model, seed);
      for (int k = 0; k < 2; ++k) {
        const cv::Mat pred = net.Predict(s.depth_m, s.image);
        const Affine f = FitAffine(pred, s);
        ASSERT_GT(f.a, 0.0) << model.name << " seed " << seed;
        const std::vector<double> e = RelativeErrors(Aligned(pred, f), s);
        const double median = Quantile(e, 0.5), p90 = Quantile(e, 0.9);
        // Mean over the 10 frames: median 0.066 / 0.079, p90 0.154 / 0.193 (stable / flicker);
        // seed offsets 1-20: those means 0.053-0.088 and <= 0.219, and no frame out of bounds.
        EXPECT_GE(median, 0.03) << model.name << " seed " << seed << " frame " << k;
        EXPECT_LE(median, 0.20) << model.name << " seed " << seed << " frame " << k;
        EXPECT_LE(p90, 0.40) << model.name << " seed " << seed << " frame " << k;
        sum_median += median, sum_p90 += p90, ++count;
      }
    }
    std::printf("[ measured ] %s: mean median rel. error %.4f, mean p90 %.4f (%d frames)\n",
                model.name.c_str(), sum_median / count, sum_p90 / count, count);
  }
}

// Bleeding: with only the edge parameters on, the background pixel next to a near surface
// (true inverse depth ratio > 1.5 within 1 px) is pulled towards the foreground by > 30%, while
// pixels in locally smooth regions stay within 2%.
TEST(SimulatedDepthNetwork, BleedsAcrossDepthEdgesOnly) {
  const Scene s = MakeScene(320, 240);
  cv::Mat inv = cv::Mat::zeros(s.depth_m.size(), CV_32F);
  s.depth_m.copyTo(inv, s.hit);
  cv::divide(1.0, inv, inv);
  inv.setTo(0, 255 - s.hit);
  cv::Mat near_max, wide_max, wide_min;
  cv::dilate(inv, near_max, cv::Mat::ones(3, 3, CV_8U));
  cv::dilate(inv, wide_max, cv::Mat::ones(25, 25, CV_8U));
  cv::erode(inv, wide_min, cv::Mat::ones(25, 25, CV_8U));
  for (const DepthNetworkModel& base : {StableModel(), FlickerModel()}) {
    DepthNetworkModel m = ErrorFree();
    m.edge_dilation_px = base.edge_dilation_px;
    m.edge_blur_sigma_px = base.edge_blur_sigma_px;
    SimulatedDepthNetwork net(m, 2);
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    const cv::Mat aligned = Aligned(pred, FitAffine(pred, s));
    std::vector<double> at_edge, smooth;
    for (int r = 0; r < inv.rows; ++r) {
      for (int c = 0; c < inv.cols; ++c) {
        if (!s.hit.at<uint8_t>(r, c)) continue;
        const float i = inv.at<float>(r, c);
        const double e = std::abs(aligned.at<float>(r, c) - i) / i;
        if (near_max.at<float>(r, c) > 1.5f * i) at_edge.push_back(e);
        if (wide_min.at<float>(r, c) > 0.f && wide_max.at<float>(r, c) < 1.1f * i &&
            wide_min.at<float>(r, c) > i / 1.1f) {
          smooth.push_back(e);
        }
      }
    }
    ASSERT_GT(at_edge.size(), 50u);
    ASSERT_GT(smooth.size(), 1000u);
    const double edge_median = Quantile(at_edge, 0.5), smooth_median = Quantile(smooth, 0.5);
    std::printf("[ measured ] %s bleeding only: median rel. error %.3f next to near edges, %.4f in "
                "smooth regions\n", base.name.c_str(), edge_median, smooth_median);
    // Measured 0.599 / 0.707 and 0.0063 / 0.0138 (stable / flicker), the same for seed offsets
    // 1-20 (no random part is on).
    EXPECT_GT(edge_median, 0.30) << base.name;
    EXPECT_LT(smooth_median, 0.02) << base.name;
  }
}

// Texture copy: with only texture on, the relative error follows the high-pass image
// (correlation > 0.9) and its RMS is a few percent, in [0.5%, 5%].
TEST(SimulatedDepthNetwork, CopiesAFewPercentOfImageTexture) {
  const Scene s = MakeScene(320, 240);
  for (const DepthNetworkModel& base : {StableModel(), FlickerModel()}) {
    DepthNetworkModel m = ErrorFree();
    m.texture_copy_gain = base.texture_copy_gain;
    SimulatedDepthNetwork net(m, 2);
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    const cv::Mat aligned = Aligned(pred, FitAffine(pred, s));
    cv::Mat mean;
    cv::boxFilter(s.image, mean, CV_32F, cv::Size(m.texture_window_px, m.texture_window_px),
                  cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
    double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int r = 0; r < pred.rows; ++r) {
      for (int c = 0; c < pred.cols; ++c) {
        if (!s.hit.at<uint8_t>(r, c)) continue;
        const double inv = 1.0 / s.depth_m.at<float>(r, c);
        const double y = aligned.at<float>(r, c) / inv - 1.0;
        const double x = s.image.at<uint8_t>(r, c) - mean.at<float>(r, c);
        n += 1, sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
      }
    }
    const double corr = (n * sxy - sx * sy) / std::sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
    const double rms = std::sqrt(syy / n);
    std::printf("[ measured ] %s texture only: RMS rel. error %.4f, correlation with high-pass "
                "image %.3f\n", base.name.c_str(), rms, corr);
    // Measured 0.0069 / 0.0104, correlation 0.994 (stable / flicker); seed offsets 1-20:
    // 0.0067-0.0070 / 0.0100-0.0106, >= 0.993.
    EXPECT_GT(corr, 0.9) << base.name;
    EXPECT_GE(rms, 0.005) << base.name;
    EXPECT_LE(rms, 0.05) << base.name;
  }
}

// Pairs whose true inverse depths differ by more than 1.5x keep their order in >= 97% of cases;
// pairs within 2% of each other do not (the network is no oracle): <= 90% agreement.
TEST(SimulatedDepthNetwork, PreservesOrderOfWellSeparatedPairsButNotOfClosePairs) {
  const Scene s = MakeScene(320, 240);
  std::vector<cv::Point> hits;
  cv::findNonZero(s.hit, hits);
  ASSERT_GT(hits.size(), 1000u);
  for (const DepthNetworkModel& model : {StableModel(), FlickerModel()}) {
    SimulatedDepthNetwork net(model, 21);
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    std::mt19937 rng(4);
    std::uniform_int_distribution<size_t> pick(0, hits.size() - 1);
    int far_total = 0, far_ok = 0, near_total = 0, near_ok = 0;
    while (far_total < 20000 || near_total < 20000) {
      const cv::Point p = hits[pick(rng)], q = hits[pick(rng)];
      const double ip = 1.0 / s.depth_m.at<float>(p), iq = 1.0 / s.depth_m.at<float>(q);
      const double ratio = std::max(ip, iq) / std::min(ip, iq);
      const bool agree = (ip > iq) == (pred.at<float>(p) > pred.at<float>(q));
      if (ratio > 1.5 && far_total < 20000) far_total++, far_ok += agree;
      if (ratio > 1.0 && ratio < 1.02 && near_total < 20000) near_total++, near_ok += agree;
    }
    const double far_frac = double(far_ok) / far_total, near_frac = double(near_ok) / near_total;
    std::printf("[ measured ] %s: order kept for %.4f of pairs with ratio > 1.5, %.4f of pairs "
                "with ratio < 1.02\n", model.name.c_str(), far_frac, near_frac);
    // Measured 0.9971 / 0.9939 and 0.543 / 0.536 (stable / flicker); seed offsets 1-20 (network
    // and pair sampling): >= 0.9889, <= 0.572.
    EXPECT_GE(far_frac, 0.97) << model.name;
    EXPECT_LE(near_frac, 0.90) << model.name;
  }
}

// Multiplying the metric depth by k is invisible to an affine-invariant network: the output
// changes by float rounding only, far below the pixel noise (~1%).
TEST(SimulatedDepthNetwork, OutputDoesNotDependOnTheScaleOfTheInputDepth) {
  const Scene s = MakeScene(320, 240);
  for (const double k : {0.01, 3.7, 1000.0}) {
    SimulatedDepthNetwork reference(FlickerModel(), 5), scaled(FlickerModel(), 5);
    const cv::Mat depth_k = s.depth_m * k;  // NaN and 0 stay sky
    for (int frame = 0; frame < 3; ++frame) {
      const cv::Mat p1 = reference.Predict(s.depth_m, s.image);
      const cv::Mat pk = scaled.Predict(depth_k, s.image);
      double lo, hi;
      cv::minMaxLoc(p1, &lo, &hi);
      const double max_diff = cv::norm(p1, pk, cv::NORM_INF);
      EXPECT_LE(max_diff, 1e-4 * hi) << "k = " << k << " frame " << frame;
    }
  }
}

// Sky enters at 1/50 of the median inverse depth: away from edges it is below every hit pixel.
TEST(SimulatedDepthNetwork, SkyGetsASmallValueAndOutputIsFinite) {
  const Scene s = MakeScene(320, 240);
  cv::Mat sky_interior;
  cv::erode(255 - s.hit, sky_interior, cv::Mat::ones(21, 21, CV_8U));
  ASSERT_GT(cv::countNonZero(sky_interior), 1000);
  for (const DepthNetworkModel& model : {StableModel(), FlickerModel()}) {
    SimulatedDepthNetwork net(model, 8);
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    ASSERT_EQ(pred.type(), CV_32FC1);
    ASSERT_EQ(pred.size(), s.depth_m.size());
    EXPECT_TRUE(cv::checkRange(pred)) << "non-finite output";
    double sky_max, hit_min, unused;
    cv::minMaxLoc(pred, &unused, &sky_max, nullptr, nullptr, sky_interior);
    cv::minMaxLoc(pred, &hit_min, &unused, nullptr, nullptr, s.hit);
    EXPECT_LT(sky_max, hit_min) << model.name;
  }
}

// Static scene: the aligned prediction of the flicker model changes from frame to frame at
// least 3x more than the stable model's, both for the shipped models and with the temporal
// model as the only difference.
TEST(SimulatedDepthNetwork, FlickerChangesFrameToFrameAtLeastThreeTimesMoreThanStable) {
  const Scene s = MakeScene(320, 240);
  const int kFrames = 12;
  const double stable = MeanFrameToFrameChange(StableModel(), 17, s, kFrames);
  const double flicker = MeanFrameToFrameChange(FlickerModel(), 17, s, kFrames);
  DepthNetworkModel stable_params_flickering = StableModel();
  stable_params_flickering.temporal = DepthNetworkModel::Temporal::kFlicker;
  const double flicker_same = MeanFrameToFrameChange(stable_params_flickering, 17, s, kFrames);
  std::printf("[ measured ] frame-to-frame median rel. change: stable %.4f, flicker %.4f "
              "(%.1fx), stable params with kFlicker %.4f (%.1fx)\n",
              stable, flicker, flicker / stable, flicker_same, flicker_same / stable);
  // Measured 10.7x and 8.7x; seed offsets 1-20: >= 9.3x and >= 7.5x.
  EXPECT_GT(stable, 0.0);  // stable is not frozen: pixel noise and drift remain
  EXPECT_GE(flicker, 3.0 * stable);
  EXPECT_GE(flicker_same, 3.0 * stable);
}

// The stable model drifts: 60 frames apart its prediction differs at least 2x more than between
// consecutive frames (AR(1) with a 200-frame correlation time).
TEST(SimulatedDepthNetwork, StableModelDriftsSlowly) {
  const Scene s = MakeScene(160, 120);
  SimulatedDepthNetwork net(StableModel(), 23);
  std::vector<cv::Mat> aligned;
  for (int k = 0; k <= 60; ++k) {
    const cv::Mat pred = net.Predict(s.depth_m, s.image);
    aligned.push_back(Aligned(pred, FitAffine(pred, s)));
  }
  double lag1 = 0;
  for (int k = 1; k <= 60; ++k) lag1 += MedianRelativeChange(aligned[k - 1], aligned[k], s);
  lag1 /= 60;
  const double lag60 = MedianRelativeChange(aligned[0], aligned[60], s);
  std::printf("[ measured ] stable drift: lag-1 change %.4f, lag-60 change %.4f\n", lag1, lag60);
  EXPECT_GE(lag60, 2.0 * lag1);  // measured 3.6x; seed offsets 1-20: >= 3.26x (1.6x margin)
}

// A video network keeps one affine relation to inverse depth while the scene comes closer (its
// output grows with inverse depth); a per-frame network renormalizes every image by its own
// content, so its relation changes with the scene. The camera approaches: every depth shrinks
// from 1x to 0.5x over 30 frames; (a_k, b_k) is frame k's fit of pred = a / z + b.
TEST(SimulatedDepthNetwork, VideoModelKeepsItsAffineWhileTheSceneComesCloser) {
  const Scene s = MakeScene(160, 120);
  auto scale_ratio = [&](const DepthNetworkModel& model) {
    SimulatedDepthNetwork net(model, 29);
    double a0 = 0.0, a_last = 0.0;
    const int kFrames = 30;
    for (int k = 0; k < kFrames; ++k) {
      Scene near = s;
      near.depth_m = s.depth_m.clone();
      const float c = static_cast<float>(1.0 - 0.5 * k / (kFrames - 1));
      near.depth_m.forEach<float>([c](float& z, const int*) { z *= c; });  // keeps 0 and NaN
      const double a = FitAffine(net.Predict(near.depth_m, near.image), near).a;
      (k == 0 ? a0 : a_last) = a;
    }
    return a_last / a0;
  };
  DepthNetworkModel fixed_affine = StableModel();
  fixed_affine.log_scale_sigma = 0.0;
  fixed_affine.shift_sigma = 0.0;
  fixed_affine.gamma_sigma = 0.0;  // the range warp bends the map as inverse depth doubles
  DepthNetworkModel per_frame = fixed_affine;
  per_frame.temporal = DepthNetworkModel::Temporal::kFlicker;
  const double video = scale_ratio(StableModel()), video_fixed = scale_ratio(fixed_affine),
               image = scale_ratio(per_frame);
  std::printf("[ measured ] a_29 / a_0 while depths halve: stable %.3f, stable with a fixed "
              "affine %.3f, per-frame normalization %.3f\n", video, video_fixed, image);
  // Measured 0.955: the distortion field's own drift (200-frame correlation) and the slow
  // normalization remain.
  EXPECT_NEAR(video_fixed, 1.0, 0.08);
  EXPECT_NEAR(video, 1.0, 0.15);  // plus the affine's drift (std ~5 % over 30 frames); 0.978
  EXPECT_NEAR(image, 0.5, 0.05);  // a per-image network follows the frame's median; 0.488
}

TEST(SimulatedDepthNetwork, IsDeterministicForASeed) {
  const Scene s = MakeScene(160, 120);
  for (const DepthNetworkModel& model : {StableModel(), FlickerModel()}) {
    SimulatedDepthNetwork a(model, 77), b(model, 77), c(model, 78);
    for (int k = 0; k < 3; ++k) {
      const cv::Mat pa = a.Predict(s.depth_m, s.image);
      const cv::Mat pb = b.Predict(s.depth_m, s.image);
      const cv::Mat pc = c.Predict(s.depth_m, s.image);
      EXPECT_EQ(cv::norm(pa, pb, cv::NORM_INF), 0.0) << model.name << " frame " << k;
      EXPECT_GT(cv::norm(pa, pc, cv::NORM_INF), 1e-3) << model.name << " frame " << k;
    }
    EXPECT_EQ(a.frame_count(), 3);
  }
}

// Runs f, expects std::invalid_argument whose message contains `needle`.
void ExpectInvalid(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' does not mention '" << needle << "'";
  }
}

TEST(SimulatedDepthNetwork, BadInputThrowsWithAClearMessage) {
  const Scene s = MakeScene(64, 48);
  SimulatedDepthNetwork net(StableModel(), 1);
  ExpectInvalid([&] { net.Predict(cv::Mat(), s.image); }, "depth_m is empty");
  ExpectInvalid([&] { net.Predict(s.depth_m, cv::Mat()); }, "image_gray is empty");
  ExpectInvalid([&] { net.Predict(s.depth_m, cv::Mat(40, 64, CV_8U, cv::Scalar(1))); },
                "size mismatch");
  cv::Mat depth64;
  s.depth_m.convertTo(depth64, CV_64F);
  ExpectInvalid([&] { net.Predict(depth64, s.image); }, "depth_m must be CV_32FC1");
  cv::Mat color;
  cv::cvtColor(s.image, color, cv::COLOR_GRAY2BGR);
  ExpectInvalid([&] { net.Predict(s.depth_m, color); }, "image_gray must be CV_8UC1");
  cv::Mat negative = s.depth_m.clone();
  negative.at<float>(30, 10) = -2.f;
  ExpectInvalid([&] { net.Predict(negative, s.image); }, "depth_m(30, 10)");
  EXPECT_EQ(net.frame_count(), 0);  // failed calls do not advance the state

  auto with = [](const std::function<void(DepthNetworkModel&)>& edit) {
    DepthNetworkModel m = StableModel();
    edit(m);
    return m;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<DepthNetworkModel, std::string>> bad = {
      {with([](auto& m) { m.name = ""; }), "name"},
      {with([](auto& m) { m.latency_s = -0.01; }), "latency_s"},
      {with([&](auto& m) { m.latency_s = nan; }), "latency_s"},
      {with([](auto& m) { m.distortion_sigma = -0.1; }), "distortion_sigma"},
      {with([](auto& m) { m.distortion_grid_cols = 1; }), "distortion_grid_cols"},
      {with([](auto& m) { m.distortion_grid_rows = 0; }), "distortion_grid_rows"},
      {with([](auto& m) { m.edge_dilation_px = -1; }), "edge_dilation_px"},
      {with([](auto& m) { m.edge_blur_sigma_px = -1; }), "edge_blur_sigma_px"},
      {with([](auto& m) { m.texture_copy_gain = 2; }), "texture_copy_gain"},
      {with([](auto& m) { m.texture_window_px = 14; }), "texture_window_px"},
      {with([](auto& m) { m.gamma_sigma = -0.1; }), "gamma_sigma"},
      {with([](auto& m) { m.pixel_noise_sigma = 0.5; }), "pixel_noise_sigma"},
      {with([](auto& m) { m.log_scale_sigma = -1; }), "log_scale_sigma"},
      {with([&](auto& m) { m.shift_mean = nan; }), "shift_mean"},
      {with([](auto& m) { m.shift_sigma = -1; }), "shift_sigma"},
      {with([](auto& m) { m.sky_inverse_fraction = 0; }), "sky_inverse_fraction"},
      {with([](auto& m) { m.temporal_correlation_frames = 0; }), "temporal_correlation_frames"},
      {with([](auto& m) { m.affine_correlation_frames = -1; }), "affine_correlation_frames"},
  };
  for (const auto& [model, field] : bad) {
    const DepthNetworkModel& m = model;  // lambdas cannot capture structured bindings (C++17)
    ExpectInvalid([&m] { SimulatedDepthNetwork(m, 1); }, field);
  }
  // The correlation time means nothing for a flicker model, so it is not checked there.
  DepthNetworkModel flicker = FlickerModel();
  flicker.temporal_correlation_frames = 0;
  flicker.affine_correlation_frames = 0;
  EXPECT_NO_THROW(SimulatedDepthNetwork(flicker, 1));
}

}  // namespace
}  // namespace mdevio::sim
