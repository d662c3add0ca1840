// SlidingWindowEstimator on synthetic feature tracks: ideal projections of a
// known landmark field from a known smooth trajectory, IMU from the
// trajectory's exact derivatives, initialization from ground truth (so the
// smoother is tested alone; the real initializer has its own tests).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/factors/so3.h"

namespace mdevio::backend {
namespace {

constexpr double kGravity = 9.81;

// Body moves on a circle of radius 2 m at 0.5 rad/s looking outward (camera z
// = body x) at landmarks on a cylinder of radius 6 m, with roll/pitch wobble
// and height oscillation so every IMU axis is excited.
struct Scene {
  std::vector<Eigen::Vector3d> landmarks;
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();
  double pixel_noise_px = 0.0;
  double td_true_s = 0.0;  // IMU time = image stamp + td_true_s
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
    // The fast wobble (~2 m/s^2) makes metric scale observable within one window.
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
  // The image taken at true (IMU-clock) time t, stamped t - td_true as a camera whose clock
  // lags by td_true would; velocities are exact (normalized units per second).
  FeatureFrame Frame(double t) {
    const Eigen::Isometry3d T_w_c = CameraPose(t);
    const double h = 1e-4;
    const Eigen::Isometry3d T_c_w_minus = CameraPose(t - h).inverse();
    const Eigen::Isometry3d T_c_w_plus = CameraPose(t + h).inverse();
    std::normal_distribution<double> noise(0.0, pixel_noise_px / 460.0);
    FeatureFrame f;
    f.t_ns = static_cast<int64_t>(std::llround((t - td_true_s) * 1e9));
    for (size_t i = 0; i < landmarks.size(); ++i) {
      const Eigen::Vector3d p = T_w_c.inverse() * landmarks[i];
      if (p.z() < 0.5 || std::abs(p.x() / p.z()) > 0.7 || std::abs(p.y() / p.z()) > 0.5) continue;
      TrackedFeature tf;
      tf.id = static_cast<int64_t>(i);
      tf.normalized_point = p / p.z();
      const Eigen::Vector3d pm = T_c_w_minus * landmarks[i], pp = T_c_w_plus * landmarks[i];
      tf.normalized_velocity = (pp.head<2>() / pp.z() - pm.head<2>() / pm.z()) / (2 * h);
      if (pixel_noise_px > 0) {
        tf.normalized_point.x() += noise(rng);
        tf.normalized_point.y() += noise(rng);
      }
      f.features.push_back(tf);
    }
    return f;
  }
};

// Ground-truth initialization (exact states and points).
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

struct FrameRecord {
  double t = 0;
  EstimatorFrameOutput out;
  double position_error_m = 0, rotation_error_deg = 0, velocity_error_mps = 0;
};

struct RunStats {
  std::vector<FrameRecord> frames;
  double max_position_error_m = 0, max_rotation_error_deg = 0, max_velocity_error_mps = 0;
  int initialized_frames = 0, failures = 0;

  // Error maxima over the initialized frames with t >= t_from.
  void Summarize(double t_from) {
    max_position_error_m = max_rotation_error_deg = max_velocity_error_mps = 0;
    initialized_frames = failures = 0;
    for (const FrameRecord& r : frames) {
      if (r.t < t_from) continue;
      if (r.out.failure) ++failures;
      if (!r.out.initialized) continue;
      ++initialized_frames;
      max_position_error_m = std::max(max_position_error_m, r.position_error_m);
      max_rotation_error_deg = std::max(max_rotation_error_deg, r.rotation_error_deg);
      max_velocity_error_mps = std::max(max_velocity_error_mps, r.velocity_error_mps);
    }
  }
};

constexpr double kImuRate = 200.0, kFrameRate = 20.0;

// Feeds [0, t_end] to the estimator; `corrupt` may alter IMU samples, `edit` the frame at t.
RunStats RunSequence(SlidingWindowEstimator* est, Scene* scene, double t_end,
                     const std::function<void(double, ImuSample*)>& corrupt = {},
                     const std::function<void(double, FeatureFrame*)>& edit = {}) {
  RunStats st;
  const int n_imu = static_cast<int>(std::round(t_end * kImuRate));
  const int stride = static_cast<int>(kImuRate / kFrameRate);
  for (int k = 0; k <= n_imu; ++k) {
    const double t = k / kImuRate;
    ImuSample s = Scene::Imu(t);
    if (corrupt) corrupt(t, &s);
    est->ProcessImu(s);
    // With a time offset, a frame is processed once the IMU runs max_abs_td_s past its stamp.
    const double lag = scene->td_true_s != 0.0 ? 0.1 : 0.0;
    if (k % stride != 0) continue;
    const double t_frame = t - lag;
    if (t_frame < scene->td_true_s) continue;  // stamped before the IMU starts
    FrameRecord r;
    r.t = t_frame;
    FeatureFrame frame = scene->Frame(t_frame);
    if (edit) edit(t_frame, &frame);
    r.out = est->ProcessFrame(frame);
    const ImuState gt = Scene::State(t_frame);
    r.position_error_m = (r.out.state.p_w_b - gt.p_w_b).norm();
    r.velocity_error_mps = (r.out.state.v_w - gt.v_w).norm();
    r.rotation_error_deg = r.out.state.q_w_b.angularDistance(gt.q_w_b) * 180.0 / M_PI;
    if (std::getenv("MDEVIO_TEST_VERBOSE"))  // per-frame diagnostics on request
      std::printf("t %.2f init %d kf %d par %.1f feat %d/%d it %d solve %.1f ms marg %.1f ms "
                  "dp %.4f dv %.4f dth %.3f ba %.3f bg %.4f %s\n", t_frame, r.out.initialized, r.out.keyframe,
                  r.out.average_parallax_px, r.out.tracked_features, r.out.features_in_problem,
                  r.out.solver_iterations, r.out.solve_ms, r.out.marginalization_ms,
                  r.position_error_m, r.velocity_error_mps, r.rotation_error_deg, r.out.state.ba.norm(), r.out.state.bg.norm(),
                  r.out.failure_reason.c_str());
    st.frames.push_back(r);
  }
  st.Summarize(0.0);
  return st;
}

TEST(SlidingWindowEstimator, TracksGroundTruthWithNoisyPixels) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  EstimatorOptions opt = Options(scene);
  SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
  const RunStats st = RunSequence(&est, &scene, 6.0);
  // 121 frames; initialization when the 11-frame window is full.
  EXPECT_EQ(st.initialized_frames, 121 - 10);
  EXPECT_EQ(st.failures, 0);
  EXPECT_EQ(est.num_initializations(), 1);
  EXPECT_EQ(est.WindowStates().size(), 10u);  // window_size keyframes after the slide
  RunStats late = st;
  late.Summarize(1.5);  // one second after initialization
  std::printf("tracking: max |dp| %.4f m, |dtheta| %.4f deg, |dv| %.4f m/s; from 1.5 s on "
              "%.4f m, %.4f deg, %.4f m/s\n", st.max_position_error_m,
              st.max_rotation_error_deg, st.max_velocity_error_mps, late.max_position_error_m,
              late.max_rotation_error_deg, late.max_velocity_error_mps);
  // 6 s, ~7 m of path, 0.5 px noise. The worst frames are the first after initialization
  // (the tilt and velocity settle); this seed (7): 3.2 cm, 0.66 deg, 4.5 cm/s; seeds 1-10:
  // worst 3.2 cm, 0.71 deg, 5.8 cm/s.
  EXPECT_LT(st.max_position_error_m, 0.05);
  EXPECT_LT(st.max_rotation_error_deg, 1.0);
  EXPECT_LT(st.max_velocity_error_mps, 0.08);
  // Settled (from 1.5 s on): this seed 1.1 cm, 0.28 deg, 1.0 cm/s; seeds 1-10: worst 1.9 cm,
  // 0.45 deg, 1.9 cm/s.
  EXPECT_LT(late.max_position_error_m, 0.05);
  EXPECT_LT(late.max_rotation_error_deg, 0.75);
  EXPECT_LT(late.max_velocity_error_mps, 0.05);
}

// Solving with the marginalization prior must match a full-batch solve of
// every frame (the prior is the Schur complement of the removed part).
TEST(SlidingWindowEstimator, MarginalizationPriorMatchesFullBatch) {
  const double t_end = 1.5;  // 31 frames
  auto run = [&](int window, bool use_prior, std::vector<WindowFrameState>* states) {
    Scene scene;
    scene.pixel_noise_px = 1.0;
    EstimatorOptions opt = Options(scene);
    opt.window_size = window;
    opt.features.keyframe_parallax_px = 1e-3;  // every frame a keyframe: only marginalize old
    opt.max_num_iterations = 20;
    SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
    est.set_use_marginalization_prior(use_prior);
    RunSequence(&est, &scene, t_end);
    est.SolveToConvergence(100);
    *states = est.WindowStates();
  };
  std::vector<WindowFrameState> batch, marg, no_prior;
  run(30, true, &batch);  // 31 frames fill the window once: one full-batch solve
  run(5, true, &marg);
  run(5, false, &no_prior);
  ASSERT_EQ(marg.size(), 5u);
  ASSERT_GE(batch.size(), 5u);
  // Without the prior a window can diverge and reset (seed 3 of the pixel noise does).
  const bool no_prior_diverged = no_prior.size() != marg.size();
  // Compare the last frames, which both estimates hold.
  double marg_err = 0, no_prior_err = 0, gt_err = 0;
  for (size_t k = 0; k < marg.size(); ++k) {
    const WindowFrameState& b = batch[batch.size() - marg.size() + k];
    ASSERT_EQ(b.t_ns, marg[k].t_ns);
    marg_err = std::max(marg_err, (marg[k].state.p_w_b - b.state.p_w_b).norm());
    if (!no_prior_diverged)
      no_prior_err = std::max(no_prior_err, (no_prior[k].state.p_w_b - b.state.p_w_b).norm());
    gt_err = std::max(gt_err, (b.state.p_w_b - Scene::State(b.t_ns * 1e-9).p_w_b).norm());
  }
  std::printf("marginalization: |marg - batch| %.5f m, |no prior - batch| %.5f m, "
              "|batch - gt| %.5f m\n", marg_err, no_prior_err, gt_err);
  // Measured (seed 7): 4.1 cm with the prior, 44 cm without, batch 1.9 cm from ground truth.
  // The prior is linearized at the first, still poor, estimates (fixed linearization point,
  // as VINS-Mono), which accounts for the remaining gap. Seeds 1-10: with the prior
  // 1.4-6.3 cm, ratio to the prior-less window at most 0.30 (seed 3: no prior diverges).
  // Until 2026-12-18 the bounds were 6 cm and 0.25x, from seed 7 alone; seeds 10 and 2
  // broke them.
  EXPECT_LT(marg_err, 0.1);
  if (!no_prior_diverged) {
    EXPECT_LT(marg_err, 0.5 * no_prior_err);
  }
}

TEST(SlidingWindowEstimator, DetectsAnInjectedImuJumpAndRecovers) {
  Scene scene;
  EstimatorOptions opt = Options(scene);
  // Dead reckoning through the corrupted samples would tie the new world to a wrong state;
  // this test checks the re-initialization itself (ground truth defines its world).
  opt.max_bridge_s = 0.0;
  SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
  // A 0.1 s spike of 300 m/s^2 at t = 2 s: the IMU prediction jumps by ~1.5 m and 30 m/s.
  RunStats st = RunSequence(&est, &scene, 5.0, [](double t, ImuSample* s) {
    if (t > 1.95 && t < 2.05) s->acc.x() += 300.0;
  });
  std::string reason;
  double t_failure = -1;
  for (const FrameRecord& r : st.frames)
    if (r.out.failure && t_failure < 0) {
      t_failure = r.t;
      reason = r.out.failure_reason;
    }
  ASSERT_GE(t_failure, 1.95) << "no failure detected after the spike";
  EXPECT_LE(t_failure, 2.2);
  EXPECT_FALSE(reason.empty());
  EXPECT_EQ(est.num_initializations(), 2);
  EXPECT_TRUE(est.initialized());
  // After re-initialization (one window of clean data later) it tracks again.
  st.Summarize(t_failure + 1.0);
  EXPECT_EQ(st.failures, 0);
  EXPECT_GT(st.initialized_frames, 30);
  EXPECT_LT(st.max_position_error_m, 0.05);
  EXPECT_LT(st.max_rotation_error_deg, 0.5);
  std::printf("failure at t = %.2f s (%s); after recovery max |dp| %.4f m\n", t_failure,
              reason.c_str(), st.max_position_error_m);
}

// A thin moment is not a divergence: 1 s with 3 tracked features, then 0.3 s with none. The
// estimator keeps going on the IMU and what it tracks; no failure, no re-initialization. With
// the opt-in min_tracked_features check the same input resets.
TEST(SlidingWindowEstimator, KeepsGoingThroughAThinStretch) {
  auto thin = [](double t, FeatureFrame* f) {
    if (t > 1.99 && t < 3.0 && f->features.size() > 3) f->features.resize(3);
    if (t > 3.49 && t < 3.8) f->features.clear();
  };
  auto run = [&](int min_tracked, RunStats* st) {
    Scene scene;
    scene.pixel_noise_px = 0.5;
    EstimatorOptions opt = Options(scene);
    opt.min_tracked_features = min_tracked;
    SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
    *st = RunSequence(&est, &scene, 6.0, {}, thin);
    const int failures = st->failures;
    st->Summarize(2.0);  // errors over the thin stretch and after it
    st->failures = failures;
    return est.num_initializations();
  };
  RunStats st, st_opt_in;
  const int inits = run(0, &st);
  const int inits_opt_in = run(10, &st_opt_in);
  std::printf("thin stretch: %d failures, max |dp| %.4f m, |dtheta| %.3f deg, |dv| %.4f m/s; "
              "with min_tracked_features 10: %d failures\n", st.failures,
              st.max_position_error_m, st.max_rotation_error_deg, st.max_velocity_error_mps,
              st_opt_in.failures);
  EXPECT_EQ(st.failures, 0);
  EXPECT_EQ(inits, 1);
  EXPECT_EQ(st.initialized_frames, 81);  // a pose for every frame from 2 s on
  // Measured 1.7 cm / 0.19 deg / 2.2 cm/s (1.3 s of near dead reckoning; exact IMU here);
  // seeds 1-10: worst 3.7 cm, 0.33 deg, 4.4 cm/s.
  EXPECT_LT(st.max_position_error_m, 0.05);
  EXPECT_LT(st.max_rotation_error_deg, 1.0);
  EXPECT_LT(st.max_velocity_error_mps, 0.1);
  EXPECT_GE(st_opt_in.failures, 1);
  EXPECT_GE(inits_opt_in, 2);
}

// After a failure, a real initializer builds a new world with its own yaw and origin. The
// estimator ties it to the old one through the IMU-propagated last good state, so the
// trajectory continues. Here every re-initialization returns the truth in a world rotated by
// 40 deg of yaw and shifted by (3, -2, 0.5) m; the features vanish for 0.3 s at t = 2 s.
TEST(SlidingWindowEstimator, ReinitializationKeepsTheWorldFrame) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  auto run = [&](double max_bridge_s, RunStats* st, bool* bridged) {
    int calls = 0;
    const Eigen::Quaterniond q_off(Eigen::AngleAxisd(40.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    const Eigen::Vector3d p_off(3.0, -2.0, 0.5);
    InitializeFn gt = GroundTruthInit(scene);
    InitializeFn init = [&](const std::vector<InitFrame>& frames, const Eigen::Isometry3d& T) {
      InitResult r = gt(frames, T);
      if (calls++ == 0) return r;
      for (ImuState& s : r.states) {
        s.p_w_b = q_off * s.p_w_b + p_off;
        s.q_w_b = q_off * s.q_w_b;
        s.v_w = q_off * s.v_w;
      }
      for (auto& [id, p] : r.points_w) p = q_off * p + p_off;
      return r;
    };
    EstimatorOptions opt = Options(scene);
    opt.max_bridge_s = max_bridge_s;
    opt.min_tracked_features = 10;  // opt-in check: makes the blank stretch a failure
    opt.reinit_from_bridge = false;  // the initializer's new world, aligned to the bridge
    SlidingWindowEstimator est(opt, InitializerOptions{}, init);
    *st = RunSequence(&est, &scene, 5.0, {}, [](double t, FeatureFrame* f) {
      if (t > 1.99 && t < 2.3) f->features.clear();
    });
    *bridged = false;
    for (const FrameRecord& r : st->frames) *bridged |= r.out.just_initialized && r.out.world_bridged;
    EXPECT_EQ(est.num_initializations(), 2);
    st->Summarize(3.0);  // well after the re-initialization
  };
  RunStats with, without;
  bool bridged_with = false, bridged_without = true;
  run(10.0, &with, &bridged_with);
  run(0.0, &without, &bridged_without);
  EXPECT_TRUE(bridged_with);
  EXPECT_FALSE(bridged_without);
  EXPECT_GT(with.initialized_frames, 30);
  // ~1 s of exact-IMU dead reckoning from the last good state: centimetres (measured in the
  // printout); the unbridged run sits in the initializer's own world, metres away.
  // Seeds 1-10: worst 4.4 cm, 0.96 deg (this seed 2.6 cm, 0.44 deg): the yaw the bridge
  // inherits from the estimate at the failure.
  EXPECT_LT(with.max_position_error_m, 0.1);
  EXPECT_LT(with.max_rotation_error_deg, 1.5);
  EXPECT_GT(without.max_position_error_m, 2.0);
  std::printf("re-initialization: bridged max |dp| %.4f m, |dtheta| %.3f deg; fresh world "
              "max |dp| %.2f m\n", with.max_position_error_m, with.max_rotation_error_deg,
              without.max_position_error_m);
}

// A re-initialization that trusts a fresh visual-inertial initialization takes its scale;
// here every re-initialization returns the truth scaled by 1.2 (a 20 % scale error, as a short
// low-texture window can give). From the bridge states, the new window keeps the old scale.
TEST(SlidingWindowEstimator, ReinitializationFromTheBridgeKeepsTheScale) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  auto run = [&](bool from_bridge, RunStats* st, double* ratio) {
    int calls = 0;
    InitializeFn gt = GroundTruthInit(scene);
    InitializeFn init = [&](const std::vector<InitFrame>& frames, const Eigen::Isometry3d& T) {
      InitResult r = gt(frames, T);
      if (calls++ == 0) return r;
      const Eigen::Vector3d p0 = r.states.front().p_w_b;
      for (ImuState& s : r.states) {
        s.p_w_b = p0 + 1.2 * (s.p_w_b - p0);
        s.v_w *= 1.2;
      }
      for (auto& [id, p] : r.points_w) p = p0 + 1.2 * (p - p0);
      return r;
    };
    EstimatorOptions opt = Options(scene);
    opt.min_tracked_features = 10;  // opt-in check: makes the blank stretch a failure
    opt.reinit_from_bridge = from_bridge;
    SlidingWindowEstimator est(opt, InitializerOptions{}, init);
    *st = RunSequence(&est, &scene, 5.0, {}, [](double t, FeatureFrame* f) {
      if (t > 1.99 && t < 2.3) f->features.clear();
    });
    *ratio = 0;
    for (const FrameRecord& r : st->frames)
      if (r.out.just_initialized && r.out.world_bridged) *ratio = r.out.reinit_scale_ratio;
    EXPECT_EQ(est.num_initializations(), 2);
    st->Summarize(2.3);  // from the re-initialization on
  };
  RunStats bridge, fresh;
  double ratio_bridge = 0, ratio_fresh = 0;
  run(true, &bridge, &ratio_bridge);
  run(false, &fresh, &ratio_fresh);
  std::printf("re-initialization scale: from the bridge x%.4f, max |dp| %.4f m, |dv| %.4f m/s; "
              "from the initializer x%.4f, max |dp| %.4f m, |dv| %.4f m/s\n", ratio_bridge,
              bridge.max_position_error_m, bridge.max_velocity_error_mps, ratio_fresh,
              fresh.max_position_error_m, fresh.max_velocity_error_mps);
  // Measured x0.966 after the first solve (the 0.3 s of dead reckoning is not exact: the
  // bridge starts from the IMU prediction of the failed frame) against the initializer's x1.20.
  // This scene's strong wobble makes scale observable within one window, so the estimator
  // then corrects the initializer's error (2.6 cm, 5 cm/s worst after the re-initialization);
  // on weakly excited motion (a ground robot) such a jump persists.
  // Seeds 1-10: bridge x0.962-1.032, initializer x1.185-1.210, worst 4.5 cm and 5.6 cm/s
  // from the bridge.
  EXPECT_NEAR(ratio_bridge, 1.0, 0.06);
  EXPECT_NEAR(ratio_fresh, 1.2, 0.03);
  EXPECT_LT(bridge.max_position_error_m, 0.07);  // measured 2.8 cm
  EXPECT_LT(bridge.max_velocity_error_mps, 0.1);  // measured 3.6 cm/s
}

// The camera clock lags the IMU by 15 ms; started from td = 0, the estimate converges to it.
TEST(SlidingWindowEstimator, EstimatesTheCameraImuTimeOffset) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  scene.td_true_s = 0.015;
  auto run = [&](bool estimate, double* td, double* err) {
    EstimatorOptions opt = Options(scene);
    opt.estimate_td = estimate;
    SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
    RunStats st = RunSequence(&est, &scene, 8.0);
    EXPECT_EQ(st.failures, 0);
    *td = est.td_s();
    // Position error at the true instant of each frame's state (stamp + td in use).
    *err = 0;
    for (const FrameRecord& r : st.frames) {
      if (!r.out.initialized || r.t < 4.0) continue;
      const ImuState gt = Scene::State(r.out.t_ns * 1e-9);
      *err = std::max(*err, (r.out.state.p_w_b - gt.p_w_b).norm());
    }
  };
  double td_est = 0, err_est = 0, td_fixed = 0, err_fixed = 0;
  run(true, &td_est, &err_est);
  run(false, &td_fixed, &err_fixed);
  std::printf("time offset: true %.4f s, estimated %.5f s; max |dp| after 4 s %.4f m "
              "(with td fixed at 0: %.4f m)\n", scene.td_true_s, td_est, err_est, err_fixed);
  // Seeds 1-10: td 14.98-15.24 ms, max |dp| after 4 s 1.0-2.4 cm.
  EXPECT_NEAR(td_est, scene.td_true_s, 0.001);
  EXPECT_EQ(td_fixed, 0.0);
  EXPECT_LT(err_est, 0.05);
}

// Refining a perturbed camera-IMU extrinsic (2 deg, 3 cm off) brings the rotation back and
// keeps the translation from drifting.
TEST(SlidingWindowEstimator, RefinesThePerturbedExtrinsic) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  EstimatorOptions opt = Options(scene);
  Eigen::Isometry3d T_wrong = scene.T_b_c;
  T_wrong.linear() = T_wrong.linear() *
      Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_wrong.translation() += Eigen::Vector3d(0.02, -0.02, 0.01);
  opt.T_b_c = T_wrong;
  opt.estimate_extrinsic = true;
  SlidingWindowEstimator est(opt, InitializerOptions{}, GroundTruthInit(scene));
  const RunStats st = RunSequence(&est, &scene, 8.0);
  EXPECT_EQ(st.failures, 0);
  const Eigen::Isometry3d T = est.T_b_c();
  const double rot_err_deg =
      Eigen::AngleAxisd(T.rotation().transpose() * scene.T_b_c.rotation()).angle() * 180.0 / M_PI;
  const double trans_err_m = (T.translation() - scene.T_b_c.translation()).norm();
  std::printf("extrinsic: start 2 deg / %.3f m off, after 8 s %.3f deg / %.4f m\n",
              (T_wrong.translation() - scene.T_b_c.translation()).norm(), rot_err_deg, trans_err_m);
  // Seeds 1-10 of the pixel noise (this test: 7): rotation 0.021-0.089 deg (measured 0.040
  // here; bound 0.3, 3.4x the worst); translation 0.68-2.45 cm (2.13 cm here). The translation
  // is weakly observable over 8 s of this motion and ends anywhere below the start; without
  // the extrinsic prior (EstimatorOptions::extrinsic_prior_sigma_m) one seed drifted to
  // 10.2 cm, more than three times the start. Bound: no worse than the start (3 cm), 1.2x
  // the worst seed (until 2026-12-18 the bound was 1.5 cm, set from one run with a wall-clock
  // solver budget: 1.47 cm alone, 4.5 cm under load).
  EXPECT_LT(rot_err_deg, 0.3);
  EXPECT_LT(trans_err_m, 0.03);
}

// A feature whose depth puts it behind a later camera of the window (a wrong initializer
// point) would make its residual fail at the start of the solve, and Ceres would then abandon
// the whole solve, leaving every frame at its IMU prediction. The estimator drops such features
// before solving, counts them, and the solve goes on.
TEST(SlidingWindowEstimator, DropsAFeatureBehindACameraBeforeSolving) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  // The first window spans 0.5 s in which the camera moves ~0.25 m along its optical axis (the
  // radial wobble). Pick a landmark seen in frames 0 and 10, and put it on its frame-0 ray at
  // the depth where frame 10 sees it 5 cm behind its image plane.
  const double t0 = 0.0, t10 = 0.5;
  const Eigen::Isometry3d T_w_c0 = scene.CameraPose(t0), T_w_c10 = scene.CameraPose(t10);
  int64_t bad_id = -1;
  Eigen::Vector3d bad_point_w = Eigen::Vector3d::Zero();
  double bad_depth0 = 0.0;
  for (size_t i = 0; i < scene.landmarks.size() && bad_id < 0; ++i) {
    const Eigen::Vector3d p0 = T_w_c0.inverse() * scene.landmarks[i];
    const Eigen::Vector3d p10 = T_w_c10.inverse() * scene.landmarks[i];
    if (p0.z() < 0.5 || std::abs(p0.x() / p0.z()) > 0.6 || std::abs(p0.y() / p0.z()) > 0.4 ||
        p10.z() < 0.5 || std::abs(p10.x() / p10.z()) > 0.6 || std::abs(p10.y() / p10.z()) > 0.4)
      continue;
    // Depth in camera 10 of the frame-0 ray point at depth s: a + b s.
    const Eigen::Vector3d ray0 = p0 / p0.z();
    const Eigen::Isometry3d T_c10_c0 = T_w_c10.inverse() * T_w_c0;
    const double a = T_c10_c0.translation().z();
    const double b = (T_c10_c0.rotation() * ray0).z();
    const double s = (-0.05 - a) / b;
    if (s < 0.15) continue;  // must stay in front of the anchor by more than min_depth_m
    bad_id = static_cast<int64_t>(i);
    bad_depth0 = s;
    bad_point_w = T_w_c0 * (ray0 * s);
  }
  ASSERT_GE(bad_id, 0) << "no landmark fits the geometry";
  const Eigen::Vector3d p10 = T_w_c10.inverse() * bad_point_w;
  ASSERT_LT(p10.z(), 0.0);

  InitializeFn gt = GroundTruthInit(scene);
  InitializeFn init = [&](const std::vector<InitFrame>& frames, const Eigen::Isometry3d& T) {
    InitResult r = gt(frames, T);
    r.points_w[bad_id] = bad_point_w;
    return r;
  };
  SlidingWindowEstimator est(Options(scene), InitializerOptions{}, init);
  const RunStats st = RunSequence(&est, &scene, 3.0);
  int dropped_at_init = -1, failed_solves = 0;
  for (const FrameRecord& r : st.frames) {
    if (r.out.just_initialized) dropped_at_init = r.out.features_behind_camera;
    failed_solves += r.out.solve_failed ? 1 : 0;
  }
  std::printf("behind camera: landmark %lld at %.3f m in its anchor, %.3f m in frame 10; "
              "dropped at initialization %d, in total %d; failed solves %d; max |dp| %.4f m\n",
              static_cast<long long>(bad_id), bad_depth0, p10.z(), dropped_at_init,
              est.num_features_behind_camera(), failed_solves, st.max_position_error_m);
  EXPECT_EQ(dropped_at_init, 1);
  EXPECT_EQ(est.num_failed_solves(), 0);
  EXPECT_EQ(failed_solves, 0);
  EXPECT_EQ(st.failures, 0);
  // Seeds 1-10: 1.6-3.2 cm (the post-initialization transient); the clean tracking bound.
  EXPECT_LT(st.max_position_error_m, 0.05);
}

// Offline the solver budget is iterations only, and nothing depends on where the allocator
// put a block (marginalization folds residuals in the problem's order): two estimators fed the
// same input in one process, whose blocks live at different addresses, agree bit for bit.
TEST(SlidingWindowEstimator, TwoRunsAgreeBitForBit) {
  auto run = [](std::vector<WindowFrameState>* states, std::vector<double>* costs) {
    Scene scene;
    scene.pixel_noise_px = 1.0;
    SlidingWindowEstimator est(Options(scene), InitializerOptions{}, GroundTruthInit(scene));
    const RunStats st = RunSequence(&est, &scene, 3.0);
    for (const FrameRecord& r : st.frames) costs->push_back(r.out.final_cost);
    *states = est.WindowStates();
  };
  std::vector<WindowFrameState> a, b;
  std::vector<double> cost_a, cost_b;
  run(&a, &cost_a);
  // Small live allocations of assorted sizes take the heap the first run freed, so the second
  // run's blocks land elsewhere and in another address order.
  std::vector<std::vector<char>> ballast;
  for (int i = 0; i < 5000; ++i) ballast.emplace_back(static_cast<size_t>(16 + (i * 37) % 400));
  run(&b, &cost_b);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(cost_a.size(), cost_b.size());
  for (size_t k = 0; k < cost_a.size(); ++k) EXPECT_EQ(cost_a[k], cost_b[k]) << "frame " << k;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t_ns, b[k].t_ns);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(a[k].state.p_w_b[i], b[k].state.p_w_b[i]);
      EXPECT_EQ(a[k].state.v_w[i], b[k].state.v_w[i]);
      EXPECT_EQ(a[k].state.bg[i], b[k].state.bg[i]);
    }
    for (int i = 0; i < 4; ++i) EXPECT_EQ(a[k].state.q_w_b.coeffs()[i], b[k].state.q_w_b.coeffs()[i]);
  }
}

// The real initializer (VisualInertialInitializer) inside the estimator: the
// world it builds is gravity-aligned with an arbitrary yaw and origin, so compare
// yaw-free quantities: speed and tilt of every tracked frame.
TEST(SlidingWindowEstimator, InitializesWithTheVisualInertialInitializer) {
  Scene scene;
  scene.pixel_noise_px = 0.5;
  SlidingWindowEstimator est(Options(scene), InitializerOptions{});
  const RunStats st = RunSequence(&est, &scene, 4.0);
  double t_init = -1, max_speed_err = 0, max_tilt_deg = 0, late_speed_err = 0;
  for (const FrameRecord& r : st.frames) {
    if (!r.out.initialized) continue;
    if (t_init < 0) t_init = r.t;
    const ImuState gt = Scene::State(r.t);
    const double speed_err = std::abs(r.out.state.v_w.norm() - gt.v_w.norm());
    max_speed_err = std::max(max_speed_err, speed_err);
    if (r.t >= t_init + 1.0) late_speed_err = std::max(late_speed_err, speed_err);
    const Eigen::Vector3d z_est = r.out.state.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d z_gt = gt.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
    max_tilt_deg = std::max(max_tilt_deg,
                            std::acos(std::min(1.0, z_est.dot(z_gt))) * 180.0 / M_PI);
  }
  std::printf("initializer: first tracked frame at %.2f s, max |speed err| %.3f m/s (%.3f "
              "from 1 s after initialization on), max tilt err %.3f deg\n", t_init,
              max_speed_err, late_speed_err, max_tilt_deg);
  ASSERT_GE(t_init, 0.0) << "never initialized";
  EXPECT_LE(t_init, 2.0);
  EXPECT_EQ(st.failures, 0);
  // Speed ~1-2 m/s. Right after initialization (this seed 0.043 m/s, 0.66 deg; seeds 1-10
  // worst 0.057 m/s, 0.71 deg; the bound was 0.05 m/s until 2026-12-18, seed 6 broke it);
  // a second later a 2 % scale error would show (this seed 0.005 m/s, seeds worst 0.012).
  EXPECT_LT(max_speed_err, 0.08);
  EXPECT_LT(late_speed_err, 0.03);
  EXPECT_LT(max_tilt_deg, 1.0);
}

}  // namespace
}  // namespace mdevio::backend
