// Learned depth inside the SlidingWindowEstimator (EstimatorOptions::depth): synthetic depth maps
// of the same scene the existing estimator test uses (landmarks on a cylinder, exact IMU,
// ground-truth initialization), handed to AddDepthMap before or after each frame, or through the
// real asynchronous DepthWorker. The maps hold a known affine function of the true inverse depth,
// d = a / z + b, in a 5x5 block around each visible landmark (NaN elsewhere), so the alignment the
// estimator finds must be lambda = d / a - b / a.
//
// Set MDEVIO_TEST_VERBOSE=1 for per-frame diagnostics.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/depth/depth_provider.h"
#include "mdevio/depth/depth_worker.h"
#include "mdevio/depth/ordinal_pair_selection.h"
#include "mdevio/factors/so3.h"

namespace mdevio::backend {
namespace {

constexpr double kGravity = 9.81;
constexpr double kFocal = 460.0, kCx = 376.0, kCy = 240.0;
const cv::Size kImageSize(752, 480);
constexpr double kImuRate = 200.0, kFrameRate = 20.0;
// The synthetic network: d = kA / z + kB (relative inverse depth), so lambda = s d + t with
// s = 1 / kA, t = -kB / kA.
constexpr double kA = 2.0, kB = 0.1;
constexpr double kTrueS = 1.0 / kA, kTrueT = -kB / kA;

bool Verbose() { return std::getenv("MDEVIO_TEST_VERBOSE") != nullptr; }

// The scene of tests/backend/test_sliding_window_estimator.cpp (copied): the body moves on a
// circle of radius 2 m at 0.5 rad/s looking outward (camera z = body x) at landmarks on a
// cylinder of radius 5.5-7 m, with roll/pitch wobble and height oscillation. Added here: pixel
// positions (pinhole f = 460, c = (376, 240) on a 752x480 image) and the depth maps.
struct Scene {
  std::vector<Eigen::Vector3d> landmarks;
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();
  double pixel_noise_px = 0.0;
  std::mt19937 rng{7};

  Scene() {
    Eigen::Matrix3d R_b_c;
    R_b_c.col(0) = Eigen::Vector3d(0, -1, 0);
    R_b_c.col(1) = Eigen::Vector3d(0, 0, -1);
    R_b_c.col(2) = Eigen::Vector3d(1, 0, 0);
    T_b_c.linear() = R_b_c;
    T_b_c.translation() = Eigen::Vector3d(0.05, 0.01, -0.02);
    std::mt19937 g(3);
    std::uniform_real_distribution<double> ang(0, 2 * M_PI), z(-2.5, 2.5), r(5.5, 7.0);
    for (int i = 0; i < 1500; ++i) {
      const double a = ang(g), rad = r(g);
      landmarks.emplace_back(rad * std::cos(a), rad * std::sin(a), z(g));
    }
  }

  static Eigen::Vector3d Position(double t) {
    return Eigen::Vector3d(2.0 * std::cos(0.5 * t) + 0.25 * std::sin(2.7 * t),
                           2.0 * std::sin(0.5 * t), 0.2 * std::sin(3.1 * t));
  }
  static Eigen::Quaterniond Rotation(double t) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(0.1 * std::sin(0.9 * t), Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(0.1 * std::sin(1.3 * t), Eigen::Vector3d::UnitX()));
  }
  static ImuState State(double t) {
    const double h = 1e-4;
    ImuState s;
    s.p_w_b = Position(t);
    s.q_w_b = Rotation(t);
    s.v_w = (Position(t + h) - Position(t - h)) / (2 * h);
    return s;
  }
  static ImuSample Imu(double t) {
    const double h = 1e-4;
    const Eigen::Vector3d a_w = (Position(t + h) - 2 * Position(t) + Position(t - h)) / (h * h);
    const Eigen::Quaterniond q = Rotation(t);
    ImuSample s;
    s.t_ns = static_cast<int64_t>(std::llround(t * 1e9));
    s.acc = q.conjugate() * (a_w + Eigen::Vector3d(0, 0, kGravity));
    s.gyr = LogQ(Eigen::Quaterniond(Rotation(t - h).conjugate() * Rotation(t + h))) / (2 * h);
    return s;
  }
  Eigen::Isometry3d CameraPose(double t) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Rotation(t).toRotationMatrix();
    T.translation() = Position(t);
    return T * T_b_c;
  }
  static bool Visible(const Eigen::Vector3d& p) {
    return p.z() >= 0.5 && std::abs(p.x() / p.z()) <= 0.7 && std::abs(p.y() / p.z()) <= 0.5;
  }
  static int64_t Stamp(double t) { return static_cast<int64_t>(std::llround(t * 1e9)); }

  FeatureFrame Frame(double t) {
    const Eigen::Isometry3d T_w_c = CameraPose(t);
    const double h = 1e-4;
    const Eigen::Isometry3d T_c_w_minus = CameraPose(t - h).inverse();
    const Eigen::Isometry3d T_c_w_plus = CameraPose(t + h).inverse();
    std::normal_distribution<double> noise(0.0, pixel_noise_px / kFocal);
    FeatureFrame f;
    f.t_ns = Stamp(t);
    for (size_t i = 0; i < landmarks.size(); ++i) {
      const Eigen::Vector3d p = T_w_c.inverse() * landmarks[i];
      if (!Visible(p)) continue;
      TrackedFeature tf;
      tf.id = static_cast<int64_t>(i);
      tf.normalized_point = p / p.z();
      const Eigen::Vector3d pm = T_c_w_minus * landmarks[i], pp = T_c_w_plus * landmarks[i];
      tf.normalized_velocity = (pp.head<2>() / pp.z() - pm.head<2>() / pm.z()) / (2 * h);
      if (pixel_noise_px > 0) {
        tf.normalized_point.x() += noise(rng);
        tf.normalized_point.y() += noise(rng);
      }
      // The tracker's pixel (the estimator samples the maps there).
      tf.pixel = Eigen::Vector2d(kFocal * tf.normalized_point.x() + kCx,
                                 kFocal * tf.normalized_point.y() + kCy);
      f.features.push_back(tf);
    }
    return f;
  }

  // The network's map at t: NaN except a 5x5 block around each visible landmark's true pixel,
  // holding a / z + b; where blocks overlap, the pixel belongs to the nearest landmark. Const and
  // free of shared state: the depth worker's thread calls it.
  cv::Mat DepthMap(double t, double a, double b) const {
    cv::Mat map(kImageSize, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    cv::Mat owner_dist(kImageSize, CV_64FC1, cv::Scalar(1e9));
    const Eigen::Isometry3d T_c_w = CameraPose(t).inverse();
    for (const Eigen::Vector3d& X : landmarks) {
      const Eigen::Vector3d p = T_c_w * X;
      if (!Visible(p)) continue;
      const double u = kFocal * p.x() / p.z() + kCx, v = kFocal * p.y() / p.z() + kCy;
      const int cu = static_cast<int>(std::lround(u)), cv_ = static_cast<int>(std::lround(v));
      const float value = static_cast<float>(a / p.z() + b);
      for (int r = cv_ - 2; r <= cv_ + 2; ++r)
        for (int c = cu - 2; c <= cu + 2; ++c) {
          if (r < 0 || c < 0 || r >= kImageSize.height || c >= kImageSize.width) continue;
          const double d2 = (c - u) * (c - u) + (r - v) * (r - v);
          if (d2 >= owner_dist.at<double>(r, c)) continue;
          owner_dist.at<double>(r, c) = d2;
          map.at<float>(r, c) = value;
        }
    }
    return map;
  }
};

InitializeFn GroundTruthInit(const Scene& scene) {
  return [&scene](const std::vector<InitFrame>& frames, const Eigen::Isometry3d&) {
    InitResult r;
    r.success = true;
    for (const InitFrame& f : frames) r.states.push_back(Scene::State(f.t_ns * 1e-9));
    for (size_t i = 0; i < scene.landmarks.size(); ++i)
      r.points_w[static_cast<int64_t>(i)] = scene.landmarks[i];
    r.scale = 1.0;
    return r;
  };
}

EstimatorOptions Options(const Scene& scene) {
  EstimatorOptions o;
  o.T_b_c = scene.T_b_c;
  o.imu.gravity_w = Eigen::Vector3d(0, 0, -kGravity);
  return o;
}

EstimatorOptions DepthOptions(const Scene& scene, bool mdi, bool residuals, bool ordinal) {
  EstimatorOptions o = Options(scene);
  o.depth.mdi = mdi;
  o.depth.depth_residuals = residuals;
  o.depth.ordinal = ordinal;
  // The paper's weight: these maps are exact (or exactly affine per frame), so a stiff prior is
  // right for them.
  o.depth.w_D = 300.0;
  // The paper's r_D in full: exact maps are independent evidence, so these tests check the
  // residual's mechanics without the complement rule, which would drop nearly every prior in
  // this well-observed scene (CorrelatedErrorPriorsOnlyComplementGeometry tests it).
  o.depth.complement_geometry = false;
  return o;
}

// Mean |lambda - lambda_true| (1/m) over the in-problem features of the current window, lambda
// in the anchor camera (true depth from the scene's pose of the anchor frame).
struct InverseDepthError {
  double sum_abs = 0.0;
  int n = 0;
  double mean() const { return n > 0 ? sum_abs / n : 0.0; }
  void Add(const InverseDepthError& o) {
    sum_abs += o.sum_abs;
    n += o.n;
  }
};

// Frame id -> its time (s), for the window frames.
std::map<int64_t, double> WindowFrameTimes(const SlidingWindowEstimator& est) {
  const std::vector<WindowFrameState> states = est.WindowStates();
  const std::deque<int64_t>& ids = est.feature_manager().frames();
  std::map<int64_t, double> out;
  if (states.size() != ids.size()) {
    ADD_FAILURE() << "window states " << states.size() << " vs feature-manager frames "
                  << ids.size();
    return out;
  }
  for (size_t k = 0; k < ids.size(); ++k) out[ids[k]] = states[k].t_ns * 1e-9;
  return out;
}

double TrueInverseDepth(const Scene& scene, double t_anchor, int64_t id) {
  return 1.0 / (scene.CameraPose(t_anchor).inverse() * scene.landmarks[static_cast<size_t>(id)]).z();
}

InverseDepthError MeasureInverseDepthError(const SlidingWindowEstimator& est, const Scene& scene,
                                           size_t max_observations = 1000) {
  InverseDepthError e;
  const std::map<int64_t, double> times = WindowFrameTimes(est);
  for (const auto& [id, feat] : est.feature_manager().features()) {
    if (!feat.in_problem || feat.observations.size() > max_observations) continue;
    const auto t = times.find(feat.anchor_frame());
    if (t == times.end()) continue;
    e.sum_abs += std::abs(feat.inv_depth[0] - TrueInverseDepth(scene, t->second, id));
    ++e.n;
  }
  return e;
}

enum class MapTiming {
  kNone,         // no maps
  kBeforeFrame,  // AddDepthMap before ProcessFrame: kept pending until the frame comes
  kAfterFrame,   // right after ProcessFrame: one frame late (the offline worker's 44 ms at 20 Hz)
};

struct FrameRecord {
  double t = 0;
  EstimatorFrameOutput out;
  double position_error_m = 0, rotation_error_deg = 0;
  bool map_accepted = false;
  // With a valid alignment: mean |s d + t - lambda_true| / lambda_true over the in-problem
  // features with a network value at their anchor (s, t: the output's, d at the anchor).
  double alignment_rel_err = -1.0;
};

struct RunStats {
  std::vector<FrameRecord> frames;
  double max_position_error_m = 0, mean_position_error_m = 0, max_rotation_error_deg = 0;
  int initialized_frames = 0, failures = 0;
  InverseDepthError depth_error;  // over the frames with t >= the depth_error_from of the run
  InverseDepthError young_depth_error;  // ... features with at most 4 observations

  void Summarize(double t_from) {
    max_position_error_m = mean_position_error_m = max_rotation_error_deg = 0;
    initialized_frames = failures = 0;
    for (const FrameRecord& r : frames) {
      if (r.t < t_from) continue;
      if (r.out.failure) ++failures;
      if (!r.out.initialized) continue;
      ++initialized_frames;
      max_position_error_m = std::max(max_position_error_m, r.position_error_m);
      mean_position_error_m += r.position_error_m;
      max_rotation_error_deg = std::max(max_rotation_error_deg, r.rotation_error_deg);
    }
    if (initialized_frames > 0) mean_position_error_m /= initialized_frames;
  }
};

struct RunConfig {
  double t_end = 6.0;
  MapTiming timing = MapTiming::kNone;
  // The network's affine map (a, b) for frame k; empty: (kA, kB).
  std::function<std::pair<double, double>(int)> affine;
  // Replaces the map of frame k (e.g. an all-NaN map); empty: Scene::DepthMap.
  std::function<cv::Mat(int, double)> make_map;
  double depth_error_from = 1e9;  // accumulate MeasureInverseDepthError from this time on
  // Called after each ProcessFrame (and the map that follows it, kAfterFrame).
  std::function<void(int, double, const EstimatorFrameOutput&)> after_frame;
};

RunStats RunSequence(SlidingWindowEstimator* est, Scene* scene, const RunConfig& cfg) {
  RunStats st;
  const int n_imu = static_cast<int>(std::round(cfg.t_end * kImuRate));
  const int stride = static_cast<int>(kImuRate / kFrameRate);
  auto map_of = [&](int k, double t) {
    if (cfg.make_map) return cfg.make_map(k, t);
    const auto [a, b] = cfg.affine ? cfg.affine(k) : std::make_pair(kA, kB);
    return scene->DepthMap(t, a, b);
  };
  for (int i = 0; i <= n_imu; ++i) {
    const double t = i / kImuRate;
    est->ProcessImu(Scene::Imu(t));
    if (i % stride != 0) continue;
    const int k = i / stride;
    FrameRecord r;
    r.t = t;
    FeatureFrame frame = scene->Frame(t);
    if (cfg.timing == MapTiming::kBeforeFrame)
      r.map_accepted = est->AddDepthMap(frame.t_ns, map_of(k, t), DepthKind::kInverse, kImageSize);
    r.out = est->ProcessFrame(frame);
    if (cfg.timing == MapTiming::kAfterFrame)
      r.map_accepted = est->AddDepthMap(frame.t_ns, map_of(k, t), DepthKind::kInverse, kImageSize);
    const ImuState gt = Scene::State(t);
    r.position_error_m = (r.out.state.p_w_b - gt.p_w_b).norm();
    r.rotation_error_deg = r.out.state.q_w_b.angularDistance(gt.q_w_b) * 180.0 / M_PI;
    if (r.out.initialized && t >= cfg.depth_error_from) {
      st.depth_error.Add(MeasureInverseDepthError(*est, *scene));
      st.young_depth_error.Add(MeasureInverseDepthError(*est, *scene, 4));
    }
    if (r.out.initialized && r.out.alignment_valid) {
      const std::map<int64_t, double> times = WindowFrameTimes(*est);
      double sum = 0;
      int n = 0;
      for (const auto& [id, f] : est->feature_manager().features()) {
        const double d = f.observations.front().mde;
        if (!f.in_problem || !std::isfinite(d)) continue;
        const double truth = TrueInverseDepth(*scene, times.at(f.anchor_frame()), id);
        sum += std::abs(r.out.alignment_s * d + r.out.alignment_t - truth) / truth;
        ++n;
      }
      if (n > 0) r.alignment_rel_err = sum / n;
    }
    if (cfg.after_frame) cfg.after_frame(k, t, r.out);
    if (Verbose())
      std::printf("t %.2f init %d feat %d/%d align %d s %.4f t %.4f corr %d/%d mdi %d dp %d "
                  "gated %d ord %d maps %d |dp| %.4f %s\n",
                  t, r.out.initialized, r.out.tracked_features, r.out.features_in_problem,
                  r.out.alignment_valid, r.out.alignment_s, r.out.alignment_t,
                  r.out.alignment_inliers, r.out.alignment_correspondences,
                  r.out.mdi_initialized, r.out.depth_priors, r.out.depth_gated_out,
                  r.out.ordinal_priors, r.out.window_frames_with_map, r.position_error_m,
                  r.out.failure_reason.c_str());
    st.frames.push_back(r);
  }
  st.Summarize(0.0);
  return st;
}

// Totals of the depth outputs over the initialized frames with t >= t_from.
struct DepthTotals {
  int frames = 0, aligned_frames = 0, frames_with_priors = 0;
  long depth_priors = 0, gated_out = 0, mdi = 0, ordinal = 0;
  double max_abs_ds = 0, max_abs_dt = 0;  // |alignment - truth| over the aligned frames
  double max_rel_err = 0;                 // max FrameRecord::alignment_rel_err
  int frames_fitting = 0;  // frames with >= 12 alignment correspondences (min_correspondences)
};

DepthTotals Totals(const RunStats& st, double t_from) {
  DepthTotals d;
  for (const FrameRecord& r : st.frames) {
    if (r.t < t_from || !r.out.initialized) continue;
    ++d.frames;
    d.depth_priors += r.out.depth_priors;
    d.gated_out += r.out.depth_gated_out;
    d.mdi += r.out.mdi_initialized;
    d.ordinal += r.out.ordinal_priors;
    d.frames_with_priors += r.out.depth_priors > 0 ? 1 : 0;
    if (r.out.alignment_valid) {
      ++d.aligned_frames;
      d.max_abs_ds = std::max(d.max_abs_ds, std::abs(r.out.alignment_s - kTrueS));
      d.max_abs_dt = std::max(d.max_abs_dt, std::abs(r.out.alignment_t - kTrueT));
      d.max_rel_err = std::max(d.max_rel_err, r.alignment_rel_err);
    }
    d.frames_fitting += r.out.alignment_correspondences >= 12 ? 1 : 0;
  }
  return d;
}

// ---------------------------------------------------------------------------------------------

// Exact maps, depth residuals (DR): the alignment recovers (s, t) = (1/a, -b/a), every tracked
// frame gets depth priors, and the trajectory is no worse than the baseline's. Both delivery
// orders: the map before its frame (kept pending) and one frame late.
TEST(DepthPriorsInEstimator, ExactMapsAlignAndAddPriors) {
  auto run = [](MapTiming timing, bool depth_on, RunStats* st, DepthMapStats* maps) {
    Scene scene;
    scene.pixel_noise_px = 0.5;
    SlidingWindowEstimator est(depth_on ? DepthOptions(scene, false, true, false)
                                        : Options(scene),
                               InitializerOptions{}, GroundTruthInit(scene));
    RunConfig cfg;
    cfg.timing = timing;
    *st = RunSequence(&est, &scene, cfg);
    *maps = est.depth_map_stats();
  };
  RunStats base, before, after;
  DepthMapStats m_base, m_before, m_after;
  run(MapTiming::kBeforeFrame, false, &base, &m_base);
  run(MapTiming::kBeforeFrame, true, &before, &m_before);
  run(MapTiming::kAfterFrame, true, &after, &m_after);

  for (const RunStats* st : {&base, &before, &after}) {
    EXPECT_EQ(st->initialized_frames, 121 - 10);
    EXPECT_EQ(st->failures, 0);
  }
  // Every map was sampled into its frame (121 frames, none too late or dropped).
  for (const DepthMapStats* m : {&m_base, &m_before, &m_after}) {
    EXPECT_EQ(m->attached, 121);
    EXPECT_EQ(m->too_late, 0);
    EXPECT_EQ(m->pending_dropped, 0);
  }
  for (const FrameRecord& r : before.frames) EXPECT_TRUE(r.map_accepted);
  for (const FrameRecord& r : after.frames) EXPECT_TRUE(r.map_accepted);

  for (const RunStats* st : {&before, &after}) {
    const char* name = st == &before ? "before" : "after";
    // The first tracked frame (0.55 s) already aligns: the features of the ground-truth window
    // have 10+ observations.
    double t_first_aligned = -1;
    for (const FrameRecord& r : st->frames)
      if (r.out.alignment_valid && t_first_aligned < 0) t_first_aligned = r.t;
    EXPECT_GE(t_first_aligned, 0.5) << name;
    EXPECT_LE(t_first_aligned, 0.6) << name;
    // The alignment stays valid and (nearly) every tracked frame has priors. With the per-frame
    // alignment a map whose fit is refused (too few correspondences with 3 deg of ray span)
    // gives no priors to the features anchored in its frame: measured one frame (3.00 s, map
    // before) with none, after a stretch of refused fits (2.65-2.90 s); every frame had priors
    // with the window-wide fit of 8c71c10.
    int tracked = 0, without_priors = 0;
    for (const FrameRecord& r : st->frames) {
      if (!r.out.initialized || r.out.just_initialized || r.t < t_first_aligned) continue;
      ++tracked;
      without_priors += r.out.depth_priors > 0 ? 0 : 1;
      EXPECT_TRUE(r.out.alignment_valid) << name << " t " << r.t;
      EXPECT_GE(r.out.window_frames_with_map, 10) << name << " t " << r.t;
    }
    EXPECT_LE(without_priors, tracked / 20) << name;
    const DepthTotals d = Totals(*st, 2.0);
    std::printf("exact maps, DR (map %s): from 2 s max |s - 1/a| %.4f, |t + b/a| %.4f, mean "
                "relative error of the aligned network %.4f (worst frame); %ld priors in %d "
                "frames, %ld gated out\n",
                name, d.max_abs_ds, d.max_abs_dt, d.max_rel_err, d.depth_priors, d.frames,
                d.gated_out);
    EXPECT_EQ(d.aligned_frames, d.frames) << name;
    // Measured: |s - 1/a| 0.026 / 0.024, |t + b/a| 0.018 / 0.014, relative error 1.0 %.
    EXPECT_LT(d.max_abs_ds, 0.05) << name;    // 10 % of s
    EXPECT_LT(d.max_abs_dt, 0.02) << name;    // ~10 % of a typical lambda (1/5 m)
    EXPECT_LT(d.max_rel_err, 0.02) << name;  // the prediction itself: 2 % of lambda
  }
  base.Summarize(1.5);
  before.Summarize(1.5);
  after.Summarize(1.5);
  std::printf("exact maps, DR: from 1.5 s max |dp| baseline %.4f m, map before %.4f m, map "
              "after %.4f m; mean %.4f / %.4f / %.4f m\n",
              base.max_position_error_m, before.max_position_error_m, after.max_position_error_m,
              base.mean_position_error_m, before.mean_position_error_m,
              after.mean_position_error_m);
  // Measured: max 1.12 cm baseline, 1.19 / 1.19 cm with r_D; mean 0.73 / 0.66 / 0.67 cm.
  EXPECT_LT(before.max_position_error_m, 1.2 * base.max_position_error_m + 0.005);
  EXPECT_LT(after.max_position_error_m, 1.2 * base.max_position_error_m + 0.005);
  EXPECT_LT(before.mean_position_error_m, 1.2 * base.mean_position_error_m + 0.002);
  EXPECT_LT(after.mean_position_error_m, 1.2 * base.mean_position_error_m + 0.002);
}

// DR+MDI with exact maps: features that appear at ~5 m and have moved 5 cm (< 1 deg of ray
// angle, not enough to triangulate) take their depth from the aligned network, and tracking
// stays within the clean bound of test_sliding_window_estimator.cpp (5 cm).
TEST(DepthPriorsInEstimator, MdiInitializesNewFeatures) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  SlidingWindowEstimator est(DepthOptions(scene, true, true, false), InitializerOptions{},
                             GroundTruthInit(scene));
  RunConfig cfg;
  cfg.timing = MapTiming::kBeforeFrame;
  std::vector<double> mdi_depth_err;  // |lambda - truth| / truth of features placed by MDI
  cfg.after_frame = [&](int, double, const EstimatorFrameOutput& out) {
    if (!out.initialized) return;
    const std::map<int64_t, double> times = WindowFrameTimes(est);
    for (const auto& [id, f] : est.feature_manager().features())
      if (f.depth_from_mde && f.in_problem && f.observations.size() == 2) {
        const double truth = TrueInverseDepth(scene, times.at(f.anchor_frame()), id);
        mdi_depth_err.push_back(std::abs(f.inv_depth[0] - truth) / truth);
      }
  };
  RunStats st = RunSequence(&est, &scene, cfg);
  const DepthTotals d = Totals(st, 0.0);
  std::sort(mdi_depth_err.begin(), mdi_depth_err.end());
  st.Summarize(1.5);
  std::printf("MDI: %ld features placed over the run; after their first solve (2 observations) "
              "median relative depth error %.4f, 90th percentile %.4f over %zu; from 1.5 s max "
              "|dp| %.4f m\n",
              d.mdi, mdi_depth_err.empty() ? -1.0 : mdi_depth_err[mdi_depth_err.size() / 2],
              mdi_depth_err.empty() ? -1.0 : mdi_depth_err[mdi_depth_err.size() * 9 / 10],
              mdi_depth_err.size(), st.max_position_error_m);
  EXPECT_EQ(st.failures, 0);
  EXPECT_GT(d.mdi, 100);
  ASSERT_GT(mdi_depth_err.size(), 50u);
  EXPECT_LT(mdi_depth_err[mdi_depth_err.size() / 2], 0.05);
  EXPECT_LT(st.max_position_error_m, 0.05);
}

// Regression test of a bug in 8c71c10 (AlignDepthAndInitialize): a feature MDI placed kept
// depth_from_mde for ever, and the alignment takes correspondences only from features with
// depth_from_mde false. With MDI on, new features are placed by MDI before triangulation could
// place them, so after one window (~2 s here) nearly every in-problem feature was MDI's and the
// alignment starved: 0 correspondences in most frames from 2 s on, (s, t) frozen (s = 0.43
// instead of 0.5 from 3.9 s on), every later MDI depth and r_D on the stale alignment. Fixed by
// clearing depth_from_mde once the feature's rays span alignment.min_ray_angle_deg; measured
// since: 71 of 81 frames with >= 12 correspondences, |s - 1/a| <= 0.026, relative error 0.9 %.
TEST(DepthPriorsInEstimator, MdiDoesNotStarveTheAlignment) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  SlidingWindowEstimator est(DepthOptions(scene, true, true, false), InitializerOptions{},
                             GroundTruthInit(scene));
  RunConfig cfg;
  cfg.timing = MapTiming::kBeforeFrame;
  const RunStats st = RunSequence(&est, &scene, cfg);
  const DepthTotals d = Totals(st, 2.0);
  std::printf("MDI and the alignment: from 2 s %d of %d frames with >= 12 correspondences; max "
              "|s - 1/a| %.4f, |t + b/a| %.4f, relative error %.4f\n",
              d.frames_fitting, d.frames, d.max_abs_ds, d.max_abs_dt, d.max_rel_err);
  EXPECT_GT(d.frames_fitting, d.frames / 2);
  EXPECT_LT(d.max_abs_ds, 0.05);
  EXPECT_LT(d.max_rel_err, 0.02);
}

// Noisy pixels (1 px), exact maps: r_D pulls each feature's inverse depth toward the aligned
// network's value, so the depths of the window are closer to the truth than from the
// reprojections alone. DR only (no MDI), so the difference is r_D's.
TEST(DepthPriorsInEstimator, DepthResidualsReduceInverseDepthError) {
  auto run = [](bool residuals, RunStats* st) {
    Scene scene;
    scene.pixel_noise_px = 1.0;
    SlidingWindowEstimator est(DepthOptions(scene, false, residuals, false), InitializerOptions{},
                               GroundTruthInit(scene));
    RunConfig cfg;
    cfg.timing = MapTiming::kBeforeFrame;
    cfg.depth_error_from = 1.5;
    *st = RunSequence(&est, &scene, cfg);
  };
  RunStats without, with;
  run(false, &without);
  run(true, &with);
  EXPECT_EQ(without.failures, 0);
  EXPECT_EQ(with.failures, 0);
  const DepthTotals d = Totals(with, 1.5);
  std::printf("inverse-depth error from 1.5 s (1 px noise): without r_D %.5f 1/m over %d, with "
              "%.5f 1/m over %d (%ld priors); features with <= 4 observations %.5f over %d, "
              "%.5f over %d\n",
              without.depth_error.mean(), without.depth_error.n, with.depth_error.mean(),
              with.depth_error.n, d.depth_priors, without.young_depth_error.mean(),
              without.young_depth_error.n, with.young_depth_error.mean(),
              with.young_depth_error.n);
  ASSERT_GT(without.depth_error.n, 1000);
  ASSERT_GT(with.depth_error.n, 1000);
  EXPECT_GT(d.depth_priors, 0);
  // Measured (seed 7): all features 0.01123 -> 0.01050 1/m (x0.94); features with <= 4
  // observations, whose reprojections constrain them least, 0.01964 -> 0.01690 (x0.86). w_D = 300
  // is weak against well-triangulated reprojections, so the gain is modest and concentrated on
  // young tracks.
  ASSERT_GT(with.young_depth_error.n, 500);
  EXPECT_LT(with.depth_error.mean(), 0.97 * without.depth_error.mean());
  EXPECT_LT(with.young_depth_error.mean(), 0.92 * without.young_depth_error.mean());
}

// A network with an error correlated across the frame (as real ones have): the value is
// (a / z + b) (1 + 0.25 x_n), x_n = x / z the normalized image column, i.e. up to ~17 % too deep
// on one side of the image and too shallow on the other, the same in every frame. Applied in
// full, r_D pulls the window toward that error; with complement_geometry (the default) the
// prior only tops up what the reprojections lack, so it acts on few features here and leaves
// the trajectory where the geometry puts it.
TEST(DepthPriorsInEstimator, CorrelatedErrorPriorsOnlyComplementGeometry) {
  auto run = [](bool residuals, bool complement, RunStats* st) {
    Scene scene;
    scene.pixel_noise_px = 1.0;
    EstimatorOptions o = DepthOptions(scene, false, residuals, false);
    o.depth.complement_geometry = complement;
    SlidingWindowEstimator est(o, InitializerOptions{}, GroundTruthInit(scene));
    RunConfig cfg;
    cfg.timing = MapTiming::kBeforeFrame;
    cfg.depth_error_from = 1.5;
    cfg.make_map = [&scene](int, double t) {
      cv::Mat m = scene.DepthMap(t, kA, kB);
      for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c) m.at<float>(r, c) *= 1.0f + 0.25f * (c - kCx) / kFocal;
      return m;
    };
    *st = RunSequence(&est, &scene, cfg);
  };
  RunStats none, full, complement;
  run(false, false, &none);
  run(true, false, &full);
  run(true, true, &complement);
  const DepthTotals d_full = Totals(full, 1.5), d_comp = Totals(complement, 1.5);
  for (RunStats* st : {&none, &full, &complement}) {
    EXPECT_EQ(st->failures, 0);
    st->Summarize(1.5);
  }
  std::printf("correlated network error, inverse-depth error from 1.5 s: no r_D %.5f, full r_D "
              "%.5f (%ld priors), complement %.5f (%ld priors) 1/m; mean |dp| %.4f / %.4f / "
              "%.4f m\n",
              none.depth_error.mean(), full.depth_error.mean(), d_full.depth_priors,
              complement.depth_error.mean(), d_comp.depth_priors, none.mean_position_error_m,
              full.mean_position_error_m, complement.mean_position_error_m);
  ASSERT_GT(none.depth_error.n, 1000);
  // The complement keeps few priors: the reprojections of this scene carry more than w_D.
  EXPECT_LT(d_comp.depth_priors, d_full.depth_priors / 10);
  // Full r_D bends the window toward the network's error (measured: mean |dp| 1.42 -> 4.68 cm;
  // the depths in their anchors stay as close, 0.0112 -> 0.0111 1/m, the poses take the error);
  // the complement stays with the geometry (1.42 cm, 134 priors against 12796).
  EXPECT_GT(full.mean_position_error_m, 2.0 * none.mean_position_error_m);
  EXPECT_LT(complement.depth_error.mean(), 1.02 * none.depth_error.mean());
  EXPECT_LT(complement.mean_position_error_m, 1.1 * none.mean_position_error_m + 0.001);
}

// A flickering network's affine per frame k (200 frames): scale a_k in [1, 3], shift b_k in
// [0, 0.2], drawn independently every frame (fixed seed).
std::vector<std::pair<double, double>> FlickeringAffine() {
  std::vector<std::pair<double, double>> affine;
  std::mt19937 g(11);
  std::uniform_real_distribution<double> scale(1.0, 3.0), shift(0.0, 0.2);
  for (int k = 0; k < 200; ++k) {
    const double a = scale(g);
    affine.emplace_back(a, shift(g));
  }
  return affine;
}

// A flickering network: every frame its own scale a_k in [1, 3] and shift b_k in [0, 0.2]. A
// track's aligned predictions then disagree across the window, and the variance gate drops
// their priors; with the gate off every feature with a network value at its anchor gets one.
TEST(DepthPriorsInEstimator, GateDropsFlickeringPriors) {
  const std::vector<std::pair<double, double>> affine = FlickeringAffine();
  auto run = [&](bool depth_on, bool gate, RunStats* st) {
    Scene scene;
    scene.pixel_noise_px = 0.5;
    EstimatorOptions opt = depth_on ? DepthOptions(scene, false, true, false) : Options(scene);
    opt.depth.gate = gate;
    SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
    RunConfig cfg;
    cfg.timing = MapTiming::kBeforeFrame;
    cfg.affine = [&](int k) { return affine.at(static_cast<size_t>(k)); };
    *st = RunSequence(&est, &scene, cfg);
  };
  RunStats base, gated, ungated;
  run(false, true, &base);
  run(true, true, &gated);
  run(true, false, &ungated);
  const DepthTotals dg = Totals(gated, 0.0), du = Totals(ungated, 0.0);
  base.Summarize(1.5);
  gated.Summarize(1.5);
  ungated.Summarize(1.5);
  std::printf("flicker: gate on %ld priors, %ld gated out (%d of %d frames aligned); gate off "
              "%ld priors, %ld gated out (%d of %d aligned); from 1.5 s max |dp| baseline %.4f m, "
              "gate on %.4f m, gate off %.4f m; mean %.4f / %.4f / %.4f m\n",
              dg.depth_priors, dg.gated_out, dg.aligned_frames, dg.frames, du.depth_priors,
              du.gated_out, du.aligned_frames, du.frames, base.max_position_error_m,
              gated.max_position_error_m, ungated.max_position_error_m,
              base.mean_position_error_m, gated.mean_position_error_m,
              ungated.mean_position_error_m);
  EXPECT_EQ(gated.failures, 0);
  EXPECT_GT(dg.aligned_frames, 0);
  EXPECT_GT(dg.gated_out, 10 * dg.depth_priors);
  EXPECT_EQ(du.gated_out, 0);
  EXPECT_GT(du.depth_priors, 10 * std::max<long>(dg.depth_priors, 1));
  EXPECT_LT(gated.max_position_error_m, 1.2 * base.max_position_error_m + 0.005);
  // Without the gate the flickering priors pull the depths, hence the trajectory, away.
  // Measured: gate on 135 priors, 18772 gated out, max 1.09 cm (baseline 1.12 cm); gate off
  // 9348 priors, 0 gated out, max 7.1 cm (31 cm with an earlier r_D).
  EXPECT_GT(ungated.max_position_error_m, 5.0 * gated.max_position_error_m);
}

// mdi_gate (not in the paper): MDI places a feature only when its aligned predictions pass the
// variance gate. With maps whose affine relation to inverse depth changes every frame, the gate
// refuses most of MDI's placements (they would sit at depths the next map contradicts); with
// exact maps it keeps nearly all of them. MDI only, so the difference is the initializations'.
TEST(DepthPriorsInEstimator, MdiGateRefusesFlickeringMapsAndKeepsExactOnes) {
  const std::vector<std::pair<double, double>> flicker = FlickeringAffine();
  auto run = [&](bool flickering, bool mdi_gate, RunStats* st) {
    Scene scene;
    scene.pixel_noise_px = 0.5;
    EstimatorOptions opt = DepthOptions(scene, true, false, false);
    opt.depth.mdi_gate = mdi_gate;
    SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
    RunConfig cfg;
    cfg.timing = MapTiming::kBeforeFrame;
    if (flickering) cfg.affine = [&](int k) { return flicker.at(static_cast<size_t>(k)); };
    *st = RunSequence(&est, &scene, cfg);
  };
  RunStats exact, exact_gated, flick, flick_gated;
  run(false, false, &exact);
  run(false, true, &exact_gated);
  run(true, false, &flick);
  run(true, true, &flick_gated);
  const long n_exact = Totals(exact, 0.0).mdi, n_exact_gated = Totals(exact_gated, 0.0).mdi;
  const long n_flick = Totals(flick, 0.0).mdi, n_flick_gated = Totals(flick_gated, 0.0).mdi;
  for (RunStats* st : {&exact, &exact_gated, &flick, &flick_gated}) st->Summarize(1.5);
  std::printf("mdi_gate: MDI placements exact maps %ld (gate %ld), flickering maps %ld (gate "
              "%ld); from 1.5 s max |dp| %.4f / %.4f / %.4f / %.4f m\n",
              n_exact, n_exact_gated, n_flick, n_flick_gated, exact.max_position_error_m,
              exact_gated.max_position_error_m, flick.max_position_error_m,
              flick_gated.max_position_error_m);
  for (const RunStats* st : {&exact, &exact_gated, &flick, &flick_gated})
    EXPECT_EQ(st->failures, 0);
  ASSERT_GT(n_exact, 100);
  ASSERT_GT(n_flick, 100);
  // Measured: exact maps 492 placements, 485 with the gate; flickering maps 417, 89 with it.
  EXPECT_GT(n_exact_gated, n_exact * 9 / 10);  // exact maps agree with themselves
  EXPECT_LT(n_flick_gated, n_flick / 3);       // flickering ones do not
  EXPECT_LT(flick_gated.max_position_error_m, 0.05);  // the clean bound of MdiInitializesNewFeatures
}

// Ordinal hinges with exact maps: the estimator adds pairs, and the order the network states is
// the true one, so the hinges are inactive at the ground-truth depths and the solution is the
// baseline's. The estimator's pairs are not visible from outside; after every frame the test
// runs the same selection (SelectOrdinalPairs on the window's in-problem features, the newest
// frame with a map as the current one, same anchors as groups) with unlimited budgets, a
// superset of the estimator's pairs, and evaluates every hinge at the truth and at the estimate.
TEST(DepthPriorsInEstimator, OrdinalHingesInactiveAtTheTruth) {
  struct Counts {
    long pairs = 0, active_at_truth = 0, active_at_estimate = 0, wrong_order_at_truth = 0;
    double max_h_truth = -1e9;  // h = lambda_far - (1 - eps) lambda_near, <= 0: inactive
  };
  auto run = [](bool ordinal, RunStats* st, Counts* counts) {
    Scene scene;
    scene.pixel_noise_px = 0.5;
    SlidingWindowEstimator est(DepthOptions(scene, false, false, ordinal), InitializerOptions{},
                               GroundTruthInit(scene));
    const depth::DepthPriorOptions& d = DepthOptions(scene, false, false, true).depth;
    depth::DepthPriorOptions all = d;
    all.max_ordinal_pairs = 1 << 30;
    all.max_pairs_per_feature = 1 << 30;
    RunConfig cfg;
    cfg.timing = MapTiming::kBeforeFrame;
    cfg.after_frame = [&](int, double, const EstimatorFrameOutput& out) {
      if (!ordinal || !out.initialized) return;
      const std::map<int64_t, double> times = WindowFrameTimes(est);
      const auto& features = est.feature_manager().features();
      int64_t current = -1;  // the newest window frame with a map
      for (const auto& [id, f] : features)
        for (const FeatureObservation& o : f.observations)
          if (std::isfinite(o.mde)) current = std::max(current, o.frame_id);
      if (current < 0) return;
      std::vector<depth::OrdinalCandidate> candidates;
      std::map<int64_t, std::map<int64_t, double>> earlier_by_frame;
      for (const auto& [id, f] : features) {
        if (!f.in_problem) continue;
        for (const FeatureObservation& o : f.observations) {
          if (!std::isfinite(o.mde)) continue;
          if (o.frame_id == current)
            candidates.push_back(depth::OrdinalCandidate{id, f.anchor_frame(), o.pixel, o.mde});
          else
            earlier_by_frame[o.frame_id][id] = o.mde;
        }
      }
      std::vector<std::map<int64_t, double>> earlier;
      for (auto& [fid, m] : earlier_by_frame) earlier.push_back(m);
      for (const depth::OrdinalPair& p : depth::SelectOrdinalPairs(candidates, earlier, all)) {
        const Feature& near = features.at(p.near_id);
        const Feature& far = features.at(p.far_id);
        const double t_anchor = times.at(near.anchor_frame());
        const double h_truth = TrueInverseDepth(scene, t_anchor, p.far_id) -
                               (1.0 - all.eps_ratio) * TrueInverseDepth(scene, t_anchor, p.near_id);
        const double h_est = far.inv_depth[0] - (1.0 - all.eps_ratio) * near.inv_depth[0];
        ++counts->pairs;
        counts->active_at_truth += h_truth > 0.0 ? 1 : 0;
        counts->wrong_order_at_truth += TrueInverseDepth(scene, t_anchor, p.far_id) >=
                                                TrueInverseDepth(scene, t_anchor, p.near_id)
                                            ? 1
                                            : 0;
        counts->active_at_estimate += h_est > 0.0 ? 1 : 0;
        counts->max_h_truth = std::max(counts->max_h_truth, h_truth);
      }
    };
    *st = RunSequence(&est, &scene, cfg);
  };
  RunStats base, ord;
  Counts none, c;
  run(false, &base, &none);
  run(true, &ord, &c);
  const DepthTotals d = Totals(ord, 0.0);
  // Same frames, same noise: the hinges, inactive near the solution, change it by rounding only
  // (they do change the Schur ordering, so not bit for bit).
  double max_dp = 0;
  ASSERT_EQ(base.frames.size(), ord.frames.size());
  for (size_t k = 0; k < base.frames.size(); ++k)
    max_dp = std::max(max_dp, (base.frames[k].out.state.p_w_b - ord.frames[k].out.state.p_w_b).norm());
  std::printf("ordinal: %ld r_O over %d frames (%d aligned); the rule on the window after each "
              "frame: %ld pairs, wrong order at the truth %ld, hinge active at the truth %ld (max "
              "h %.2e 1/m), at the estimate %ld; max |p_ord - p_base| %.2e m\n",
              d.ordinal, d.frames, d.aligned_frames, c.pairs, c.wrong_order_at_truth,
              c.active_at_truth, c.max_h_truth, c.active_at_estimate, max_dp);
  EXPECT_EQ(ord.failures, 0);
  EXPECT_GT(d.ordinal, 0);
  ASSERT_GT(c.pairs, 1000);
  // The network's order is the true one for every pair.
  EXPECT_EQ(c.wrong_order_at_truth, 0);
  // The hinge's margin is another matter: eta (5 %) is checked on the network values of the
  // CURRENT frame, the hinge demands lambda_far < (1 - eps) lambda_near (eps 2 %) in the ANCHOR
  // camera. For two points ~60 px apart, z-depths in a camera rotated by ~15 deg differ by a few
  // percent from the current frame's, so a pair with 5 % in the current frame can have < 2 % in
  // its anchor: the hinge is then active at the truth and pulls (by < 1 % of lambda; w_O = 10
  // makes it negligible here). Measured: 2 of 1658 pairs, max h 1.9e-3 1/m (~1 % of lambda).
  EXPECT_LE(c.active_at_truth, c.pairs / 100);
  EXPECT_LT(c.max_h_truth, 0.01 * 0.33);  // 1 % of the largest lambda in the scene (1/3 m)
  // Inactive near the solution, the hinges change it by rounding only (they change the Schur
  // ordering, so not bit for bit): measured 9e-8 m.
  EXPECT_LT(max_dp, 1e-6);
}

// Marginalization with depth residuals (as MarginalizationPriorMatchesFullBatch in
// test_sliding_window_estimator.cpp): every frame a keyframe, a window of 8 against one of 30.
// The estimator adds r_D only on tracked frames (not in the initialization solve), so the long
// window runs two frames past its initialization at frame 30: frames 0 and 1 are marginalized
// at the converged 31-frame solution (an almost exact prior), the rest is one batch with r_D.
// Both end with SolveToConvergence; the last 8 frames are compared.
TEST(DepthPriorsInEstimator, MarginalizationWithDepthResidualsMatchesBatch) {
  const double t_end = 1.6;  // 33 frames
  auto run = [&](int window, bool depth_on, std::vector<WindowFrameState>* states,
                 DepthTotals* totals) {
    Scene scene;
    scene.pixel_noise_px = 1.0;
    EstimatorOptions opt = depth_on ? DepthOptions(scene, false, true, false) : Options(scene);
    opt.window_size = window;
    opt.features.keyframe_parallax_px = 1e-3;  // every frame a keyframe: only marginalize old
    opt.max_num_iterations = 20;
    SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
    RunConfig cfg;
    cfg.t_end = t_end;
    cfg.timing = MapTiming::kBeforeFrame;
    const RunStats st = RunSequence(&est, &scene, cfg);
    EXPECT_EQ(st.failures, 0);
    est.SolveToConvergence(100);
    *states = est.WindowStates();
    *totals = Totals(st, 0.0);
  };
  std::vector<WindowFrameState> batch, batch_nd;
  DepthTotals tb, tbn;
  run(30, true, &batch, &tb);
  run(30, false, &batch_nd, &tbn);
  auto gap = [](const std::vector<WindowFrameState>& b, const std::vector<WindowFrameState>& m,
                double* gt_err) {
    double err = 0;
    *gt_err = 0;
    for (size_t k = 0; k < m.size(); ++k) {
      const WindowFrameState& bk = b[b.size() - m.size() + k];
      EXPECT_EQ(bk.t_ns, m[k].t_ns);
      err = std::max(err, (m[k].state.p_w_b - bk.state.p_w_b).norm());
      *gt_err = std::max(*gt_err, (m[k].state.p_w_b - Scene::State(m[k].t_ns * 1e-9).p_w_b).norm());
    }
    return err;
  };
  // Window 8: with 5 frames (0.25 s) the per-frame alignment is fitted on features triangulated
  // over a few centimetres of baseline, 12 % off (mean relative error of the aligned network),
  // and r_D then holds the window 12 cm from the batch (4.6 cm without depth); from 8 frames on
  // the alignment is within 3 % and the gap is the depth-free one.
  const int w = 8;
  std::vector<WindowFrameState> marg, marg_nd;
  DepthTotals tm, tmn;
  run(w, true, &marg, &tm);
  run(w, false, &marg_nd, &tmn);
  ASSERT_EQ(marg.size(), static_cast<size_t>(w));
  ASSERT_EQ(marg_nd.size(), static_cast<size_t>(w));
  ASSERT_GE(batch.size(), static_cast<size_t>(w));
  double gt_depth = 0, gt_nd = 0, gt_b = 0, gt_bn = 0;
  const double err_depth = gap(batch, marg, &gt_depth);
  const double err_nd = gap(batch_nd, marg_nd, &gt_nd);
  gap(batch, batch, &gt_b);
  gap(batch_nd, batch_nd, &gt_bn);
  std::printf("marginalization, window %d: |marg - batch| with r_D %.5f m, without %.5f m; "
              "|marg - gt| %.5f / %.5f m; |batch - gt| %.5f / %.5f m; priors: batch %ld in %d "
              "frames, window %ld in %d; worst mean relative error of the alignment %.4f (batch "
              "%.4f)\n",
              w, err_depth, err_nd, gt_depth, gt_nd, gt_b, gt_bn, tb.depth_priors,
              tb.frames_with_priors, tm.depth_priors, tm.frames_with_priors, tm.max_rel_err,
              tb.max_rel_err);
  // Measured: 3.42 cm with r_D, 3.20 cm without; the batch 2.0 cm from the truth either way;
  // priors in 15 of the 28 tracked frames of the window (per-frame fits refused in the others).
  EXPECT_GT(tb.frames_with_priors, 0);
  EXPECT_GT(tm.frames_with_priors, 10);
  EXPECT_LT(tm.max_rel_err, 0.05);
  EXPECT_LT(err_depth, 0.06);
  EXPECT_LT(err_depth, 1.5 * err_nd + 0.01);
}

// Offline runs repeat bit for bit with every depth variant on (alignment RANSAC seeded, pairs
// chosen deterministically, residuals added in feature order).
TEST(DepthPriorsInEstimator, TwoRunsWithDepthAgreeBitForBit) {
  auto run = [](std::vector<WindowFrameState>* states, std::vector<EstimatorFrameOutput>* outs) {
    Scene scene;
    scene.pixel_noise_px = 1.0;
    SlidingWindowEstimator est(DepthOptions(scene, true, true, true), InitializerOptions{},
                               GroundTruthInit(scene));
    RunConfig cfg;
    cfg.t_end = 3.0;
    cfg.timing = MapTiming::kAfterFrame;
    const RunStats st = RunSequence(&est, &scene, cfg);
    for (const FrameRecord& r : st.frames) outs->push_back(r.out);
    *states = est.WindowStates();
  };
  std::vector<WindowFrameState> a, b;
  std::vector<EstimatorFrameOutput> oa, ob;
  run(&a, &oa);
  std::vector<std::vector<char>> ballast;  // the second run's blocks land elsewhere
  for (int i = 0; i < 5000; ++i) ballast.emplace_back(static_cast<size_t>(16 + (i * 37) % 400));
  run(&b, &ob);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(oa.size(), ob.size());
  long priors = 0, ordinal = 0, mdi = 0;
  for (size_t k = 0; k < oa.size(); ++k) {
    EXPECT_EQ(oa[k].final_cost, ob[k].final_cost) << "frame " << k;
    EXPECT_EQ(oa[k].alignment_s, ob[k].alignment_s) << "frame " << k;
    EXPECT_EQ(oa[k].alignment_t, ob[k].alignment_t) << "frame " << k;
    EXPECT_EQ(oa[k].depth_priors, ob[k].depth_priors) << "frame " << k;
    EXPECT_EQ(oa[k].ordinal_priors, ob[k].ordinal_priors) << "frame " << k;
    EXPECT_EQ(oa[k].mdi_initialized, ob[k].mdi_initialized) << "frame " << k;
    priors += oa[k].depth_priors;
    ordinal += oa[k].ordinal_priors;
    mdi += oa[k].mdi_initialized;
  }
  EXPECT_GT(priors, 0);
  EXPECT_GT(ordinal, 0);
  std::printf("determinism: %ld r_D, %ld r_O, %ld MDI in each run\n", priors, ordinal, mdi);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t_ns, b[k].t_ns);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(a[k].state.p_w_b[i], b[k].state.p_w_b[i]);
      EXPECT_EQ(a[k].state.v_w[i], b[k].state.v_w[i]);
      EXPECT_EQ(a[k].state.bg[i], b[k].state.bg[i]);
    }
    for (int i = 0; i < 4; ++i)
      EXPECT_EQ(a[k].state.q_w_b.coeffs()[i], b[k].state.q_w_b.coeffs()[i]);
  }
}

// AddDepthMap's bookkeeping: too late, pending, malformed maps.
TEST(DepthPriorsInEstimator, AddDepthMapBookkeeping) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  SlidingWindowEstimator est(DepthOptions(scene, true, true, true), InitializerOptions{},
                             GroundTruthInit(scene));
  const cv::Mat good = scene.DepthMap(0.0, kA, kB);
  // Malformed maps throw before anything is stored.
  EXPECT_THROW(est.AddDepthMap(0, cv::Mat(), DepthKind::kInverse, kImageSize),
               std::invalid_argument);
  EXPECT_THROW(est.AddDepthMap(0, cv::Mat(100, 100, CV_32FC1, cv::Scalar(1.0f)),
                               DepthKind::kInverse, kImageSize),
               std::invalid_argument);  // aspect 1 vs 1.57
  EXPECT_THROW(est.AddDepthMap(0, cv::Mat(480, 752, CV_8UC1, cv::Scalar(1)), DepthKind::kInverse,
                               kImageSize),
               std::invalid_argument);  // not CV_32FC1
  EXPECT_EQ(est.depth_map_stats().attached, 0);
  // A half-resolution map has the image's aspect ratio: accepted (kept pending).
  cv::Mat half;
  cv::resize(good, half, cv::Size(376, 240), 0, 0, cv::INTER_NEAREST);
  EXPECT_TRUE(est.AddDepthMap(0, half, DepthKind::kInverse, kImageSize));
  // A pending map for a stamp no frame has: dropped when the next frame passes it.
  EXPECT_TRUE(est.AddDepthMap(Scene::Stamp(0.025), good, DepthKind::kInverse, kImageSize));

  RunConfig cfg;
  cfg.t_end = 2.0;
  const RunStats st = RunSequence(&est, &scene, cfg);
  EXPECT_EQ(st.failures, 0);
  EXPECT_EQ(est.depth_map_stats().attached, 1);         // the half-resolution map, frame 0
  EXPECT_EQ(est.depth_map_stats().pending_dropped, 1);  // the one at 25 ms
  EXPECT_EQ(est.depth_map_stats().too_late, 0);
  // Frame 0 left the window long ago: the map is unused and counted.
  EXPECT_FALSE(est.AddDepthMap(0, good, DepthKind::kInverse, kImageSize));
  EXPECT_FALSE(est.AddDepthMap(Scene::Stamp(0.5), good, DepthKind::kInverse, kImageSize));
  EXPECT_EQ(est.depth_map_stats().too_late, 2);
  EXPECT_EQ(est.depth_map_stats().attached, 1);
  // The newest frame is still in the window: attached.
  EXPECT_TRUE(est.AddDepthMap(Scene::Stamp(2.0), scene.DepthMap(2.0, kA, kB), DepthKind::kInverse,
                              kImageSize));
  EXPECT_EQ(est.depth_map_stats().attached, 2);
  // Only 8 maps wait for frames still to come: the oldest are dropped and counted.
  for (int k = 1; k <= 10; ++k)
    EXPECT_TRUE(est.AddDepthMap(Scene::Stamp(2.0 + 0.05 * k), good, DepthKind::kInverse,
                                kImageSize));
  EXPECT_EQ(est.depth_map_stats().pending_dropped, 1 + 2);
}

// Maps without a single usable value (NaN, +Inf, 0, negative) are sampled into their frames but
// give no correspondences, so no alignment, no MDI, no priors; nothing throws.
TEST(DepthPriorsInEstimator, InvalidOnlyMapsAddNothing) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  SlidingWindowEstimator est(DepthOptions(scene, true, true, true), InitializerOptions{},
                             GroundTruthInit(scene));
  const float fills[] = {std::numeric_limits<float>::quiet_NaN(),
                         std::numeric_limits<float>::infinity(), 0.0f, -1.0f};
  RunConfig cfg;
  cfg.t_end = 3.0;
  cfg.timing = MapTiming::kBeforeFrame;
  cfg.make_map = [&](int k, double) {
    return cv::Mat(kImageSize, CV_32FC1, cv::Scalar(fills[k % 4]));
  };
  RunStats st;
  ASSERT_NO_THROW(st = RunSequence(&est, &scene, cfg));
  EXPECT_EQ(st.failures, 0);
  EXPECT_EQ(st.initialized_frames, 61 - 10);
  EXPECT_EQ(est.depth_map_stats().attached, 61);
  const DepthTotals d = Totals(st, 0.0);
  EXPECT_EQ(d.aligned_frames, 0);
  EXPECT_EQ(d.depth_priors + d.gated_out + d.mdi + d.ordinal, 0);
  for (const FrameRecord& r : st.frames) {
    if (!r.out.initialized || r.out.just_initialized) continue;
    EXPECT_EQ(r.out.alignment_correspondences, 0);
    EXPECT_FALSE(r.out.alignment_refused.empty());
  }
  for (const auto& [id, f] : est.feature_manager().features())
    for (const FeatureObservation& o : f.observations) {
      EXPECT_TRUE(std::isnan(o.mde));
      EXPECT_TRUE(std::isnan(o.mde_max));
    }
}

// The real asynchronous worker (offline mode, 0.2 s simulated latency at 20 Hz) with a fake
// provider that renders the synthetic map for the stamp on the worker's thread: the estimator
// processes every frame, maps come 4 frames late (the queue of one keeps the newest request),
// and priors still appear.
class SceneDepthProvider : public depth::DepthProvider {
 public:
  explicit SceneDepthProvider(const Scene* scene) : scene_(scene) {}
  depth::DepthPrediction Predict(const cv::Mat&, int64_t t_ns) override {
    depth::DepthPrediction p;
    p.t_ns = t_ns;
    p.map = scene_->DepthMap(t_ns * 1e-9, kA, kB);
    p.kind = DepthKind::kInverse;
    return p;
  }
  std::string name() const override { return "test:scene"; }
  double latency_s() const override { return 0.2; }

 private:
  const Scene* scene_;
};

TEST(DepthPriorsInEstimator, AsyncWorkerDeliversLateMapsAndPriorsAppear) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  SlidingWindowEstimator est(DepthOptions(scene, true, true, false), InitializerOptions{},
                             GroundTruthInit(scene));
  depth::DepthWorker worker(std::make_unique<SceneDepthProvider>(&scene),
                            depth::DepthWorkerOptions{});
  ASSERT_EQ(worker.latency_ns(), 200'000'000);
  const cv::Mat image(kImageSize, CV_8UC1, cv::Scalar(128));
  const double t_end = 6.0;
  const int n_imu = static_cast<int>(std::round(t_end * kImuRate));
  const int stride = static_cast<int>(kImuRate / kFrameRate);
  std::map<int64_t, int> frame_of_stamp;
  std::vector<int> lateness;  // frames between a map's frame and its arrival
  int outputs = 0, accepted = 0, rejected = 0, frames = 0;
  RunStats st;
  for (int i = 0; i <= n_imu; ++i) {
    const double t = i / kImuRate;
    est.ProcessImu(Scene::Imu(t));
    if (i % stride != 0) continue;
    const int k = i / stride;
    ++frames;
    FeatureFrame frame = scene.Frame(t);
    frame_of_stamp[frame.t_ns] = k;
    worker.Submit(image, frame.t_ns);
    // The maps usable now (earlier frames'), then the frame.
    for (depth::DepthPrediction& p : worker.TakeReady(frame.t_ns)) {
      ASSERT_FALSE(p.map.empty()) << p.error;
      lateness.push_back(k - frame_of_stamp.at(p.t_ns));
      if (est.AddDepthMap(p.t_ns, p.map, p.kind, kImageSize)) ++accepted;
      else ++rejected;
    }
    FrameRecord r;
    r.t = t;
    r.out = est.ProcessFrame(frame);
    ++outputs;
    r.position_error_m = (r.out.state.p_w_b - Scene::State(t).p_w_b).norm();
    st.frames.push_back(r);
  }
  worker.Stop();
  st.Summarize(1.5);
  const DepthTotals d = Totals(st, 0.0);
  const depth::DepthWorkerStats ws = worker.stats();
  std::printf("async worker: %d frames, %lld submitted, %lld started, %lld dropped, %zu maps "
              "delivered (lateness %d-%d frames), %d attached, %d too late; %ld priors in %d of "
              "%d frames, %ld MDI; from 1.5 s max |dp| %.4f m\n",
              frames, static_cast<long long>(ws.submitted), static_cast<long long>(ws.started),
              static_cast<long long>(ws.dropped), lateness.size(),
              lateness.empty() ? -1 : *std::min_element(lateness.begin(), lateness.end()),
              lateness.empty() ? -1 : *std::max_element(lateness.begin(), lateness.end()),
              accepted, rejected, d.depth_priors, d.frames_with_priors, d.frames, d.mdi,
              st.max_position_error_m);
  EXPECT_EQ(outputs, 121);
  EXPECT_EQ(ws.submitted, 121);
  EXPECT_EQ(st.failures, 0);
  ASSERT_FALSE(lateness.empty());
  // The server is busy 0.2 s (4 frames) per map and the queue keeps the newest request: the
  // first map comes 4 frames late; after it, the request that waited (frame k + 3, submitted
  // while frame k was computed) starts when the server frees at frame k + 4 and arrives at
  // k + 8, 5 frames after its own. So one map per 4 frames, 4 or 5 frames late.
  EXPECT_EQ(lateness.front(), 4);
  for (size_t i = 1; i < lateness.size(); ++i) EXPECT_EQ(lateness[i], 5) << "map " << i;
  EXPECT_GE(lateness.size(), 121u / 4 - 1);
  EXPECT_EQ(est.depth_map_stats().attached + est.depth_map_stats().too_late,
            static_cast<int64_t>(lateness.size()));
  EXPECT_GT(d.frames_with_priors, 0);
  EXPECT_GT(d.aligned_frames, 0);
  EXPECT_LT(st.max_position_error_m, 0.05);
}
}  // namespace
}  // namespace mdevio::backend
