#include "mdevio/backend/sliding_window_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include <ceres/solver.h>

#include "mdevio/factors/imu_factor.h"
#include "mdevio/factors/marginalization.h"
#include "mdevio/factors/marginalization_prior_factor.h"
#include "mdevio/factors/reprojection_factor.h"
#include "mdevio/factors/reprojection_td_factor.h"
#include "mdevio/factors/so3.h"
#include "sliding_window_frame.h"

namespace mdevio::backend {
namespace {

constexpr int64_t kInitAttemptPeriodNs = 100'000'000;  // 0.1 s between attempts (VINS-Mono)

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::Isometry3d PoseOf(const double* p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return T;
}

void SetPose(const Eigen::Isometry3d& T, double* p) {
  const Eigen::Quaterniond q(T.rotation());
  p[0] = T.translation().x();
  p[1] = T.translation().y();
  p[2] = T.translation().z();
  p[3] = q.x();
  p[4] = q.y();
  p[5] = q.z();
  p[6] = q.w();
}

}  // namespace

namespace {

// The IMU factor of a frame interval with an IMU gap: the motion rows (whitened p, theta, v)
// scaled by sqrt(w), the bias random-walk rows kept. The whitening U is upper triangular in the
// order (p, theta, v, ba, bg), so its bias rows involve the biases alone: the biases stay
// continuous across the gap while the interpolated motion barely counts.
class ImuGapFactor : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  ImuGapFactor(std::shared_ptr<const ImuPreintegration> pre, double weight)
      : inner_(std::move(pre)), scale_(std::sqrt(weight)) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!inner_.Evaluate(parameters, residuals, jacobians)) return false;
    constexpr int kMotionRows = 9;
    constexpr int kSizes[4] = {7, 9, 7, 9};
    for (int i = 0; i < kMotionRows; ++i) residuals[i] *= scale_;
    if (jacobians)
      for (int b = 0; b < 4; ++b)
        if (jacobians[b])
          for (int i = 0; i < kMotionRows * kSizes[b]; ++i) jacobians[b][i] *= scale_;
    return true;
  }

 private:
  ImuFactor inner_;
  double scale_;
};

}  // namespace

SlidingWindowEstimator::SlidingWindowEstimator(const EstimatorOptions& options,
                                               const InitializerOptions& init_options,
                                               InitializeFn init)
    : options_(options),
      initialize_(std::move(init)),
      features_(options.features),
      huber_(options.huber_loss_px),
      alignment_(options.depth.alignment) {
  options_.Validate();
  if (!initialize_) {
    auto initializer = std::make_shared<VisualInertialInitializer>(init_options);
    initialize_ = [initializer](const std::vector<InitFrame>& frames,
                                const Eigen::Isometry3d& T_b_c) {
      return initializer->Initialize(frames, T_b_c);
    };
  }
  SetPose(options_.T_b_c, T_b_c_);
  td_[0] = options_.td_s;
  if (options_.depth.depth_huber > 0.0)
    depth_huber_ = std::make_unique<ceres::HuberLoss>(options_.depth.depth_huber);
}

SlidingWindowEstimator::~SlidingWindowEstimator() = default;

Eigen::Isometry3d SlidingWindowEstimator::T_b_c() const { return PoseOf(T_b_c_); }

ImuState SlidingWindowEstimator::StateOf(const Frame& f) {
  ImuState s;
  s.p_w_b = Eigen::Vector3d(f.pose[0], f.pose[1], f.pose[2]);
  s.q_w_b = Eigen::Quaterniond(f.pose[6], f.pose[3], f.pose[4], f.pose[5]).normalized();
  s.v_w = Eigen::Map<const Eigen::Vector3d>(f.speed_bias);
  s.ba = Eigen::Map<const Eigen::Vector3d>(f.speed_bias + 3);
  s.bg = Eigen::Map<const Eigen::Vector3d>(f.speed_bias + 6);
  return s;
}

void SlidingWindowEstimator::SetState(const ImuState& s, Frame* f) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = s.q_w_b.normalized().toRotationMatrix();
  T.translation() = s.p_w_b;
  SetPose(T, f->pose);
  Eigen::Map<Eigen::Vector3d>(f->speed_bias) = s.v_w;
  Eigen::Map<Eigen::Vector3d>(f->speed_bias + 3) = s.ba;
  Eigen::Map<Eigen::Vector3d>(f->speed_bias + 6) = s.bg;
}

std::vector<WindowFrameState> SlidingWindowEstimator::WindowStates() const {
  std::vector<WindowFrameState> out;
  for (const auto& f : window_) out.push_back(WindowFrameState{f->t_ns, StateOf(*f)});
  return out;
}

CameraPoses SlidingWindowEstimator::CameraPosesOfWindow() const {
  CameraPoses poses;
  const Eigen::Isometry3d T_b_c = PoseOf(T_b_c_);
  for (const auto& f : window_) poses.emplace(f->id, PoseOf(f->pose) * T_b_c);
  return poses;
}

bool SlidingWindowEstimator::ProcessImu(const ImuSample& sample) {
  // A driver glitch must not end the run: bad samples are dropped and counted, never used.
  if (!sample.acc.allFinite() || !sample.gyr.allFinite()) {
    ++imu_stats_.non_finite;
    return false;
  }
  if (!imu_.empty() && sample.t_ns <= imu_.back().t_ns) {
    ++imu_stats_.non_increasing;
    return false;
  }
  if (!imu_.empty()) {
    const double dt = (sample.t_ns - imu_.back().t_ns) * 1e-9;
    if (dt > options_.max_imu_gap_s) {
      ++imu_stats_.gaps;
      imu_stats_.longest_gap_s = std::max(imu_stats_.longest_gap_s, dt);
    }
  }
  const double acc_range = options_.acc_range_mps2, gyr_range = options_.gyr_range_radps;
  if ((acc_range > 0 && sample.acc.cwiseAbs().maxCoeff() >= acc_range) ||
      (gyr_range > 0 && sample.gyr.cwiseAbs().maxCoeff() >= gyr_range))
    ++imu_stats_.saturated;
  ++imu_stats_.accepted;
  imu_.push_back(sample);
  return true;
}

std::vector<ImuSample> SlidingWindowEstimator::ImuBetween(int64_t t0_ns, int64_t t1_ns) const {
  std::vector<ImuSample> out;
  if (imu_.empty() || imu_.front().t_ns > t0_ns || imu_.back().t_ns < t1_ns) {
    std::ostringstream os;
    os << "SlidingWindowEstimator::ProcessFrame: IMU samples ["
       << (imu_.empty() ? 0 : imu_.front().t_ns) << ", " << (imu_.empty() ? 0 : imu_.back().t_ns)
       << "] ns do not cover the frame interval [" << t0_ns << ", " << t1_ns << "] ns";
    throw std::runtime_error(os.str());
  }
  // The last sample at or before t0 through the first at or after t1.
  auto begin = std::upper_bound(imu_.begin(), imu_.end(), t0_ns,
                                [](int64_t t, const ImuSample& s) { return t < s.t_ns; });
  if (begin != imu_.begin()) --begin;
  auto end = std::lower_bound(imu_.begin(), imu_.end(), t1_ns,
                              [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
  if (end != imu_.end()) ++end;
  out.assign(begin, end);
  return out;
}

EstimatorFrameOutput SlidingWindowEstimator::ProcessFrame(const FeatureFrame& frame) {
  const auto t_start = std::chrono::steady_clock::now();
  EstimatorFrameOutput out;
  const double td_meas = td_[0];
  const int64_t t_ns = frame.t_ns + static_cast<int64_t>(std::llround(td_meas * 1e9));
  out.t_ns = t_ns;
  out.td_s = td_meas;
  if (!window_.empty() && t_ns <= window_.back()->t_ns) {
    std::ostringstream os;
    os << "SlidingWindowEstimator::ProcessFrame: frame t_ns " << frame.t_ns
       << " is not after the previous frame";
    throw std::invalid_argument(os.str());
  }

  auto f = std::make_unique<Frame>();
  f->id = next_frame_id_++;
  f->t_ns = t_ns;
  f->image_t_ns = frame.t_ns;
  ImuState predicted;
  if (!window_.empty()) {
    Frame* prev = NewestFrame();
    f->imu_samples = ImuBetween(prev->t_ns, t_ns);
    const ImuState s_prev = StateOf(*prev);
    f->imu = std::make_shared<ImuPreintegration>(
        IntegrateImuInterval(f->imu_samples, prev->t_ns, t_ns, options_.imu, s_prev.ba, s_prev.bg));
    predicted = initialized_ ? f->imu->Predict(s_prev) : s_prev;
    SetState(predicted, f.get());
  } else {
    ImuBetween(t_ns, t_ns);  // the first frame must be covered too
  }
  if (bridge_) {
    PropagateBridge(t_ns);
    if (bridge_) f->bridged = *bridge_;
  }
  // Samples before the newest frame are not needed again.
  while (imu_.size() > 2 && imu_[1].t_ns <= t_ns) imu_.pop_front();

  std::map<int64_t, NewObservation> observations;
  for (const TrackedFeature& tf : frame.features)
    observations[tf.id] = NewObservation{tf.normalized_point, tf.normalized_velocity, tf.pixel};
  const KeyframeDecision decision = features_.AddFrame(f->id, observations, td_meas);
  out.keyframe = decision.second_newest_is_keyframe;
  out.average_parallax_px = decision.average_parallax_px;
  out.tracked_features = decision.tracked;

  Frame* previous = window_.empty() ? nullptr : NewestFrame();
  frames_by_id_[f->id] = f.get();
  // A depth map that arrived before its frame (a synchronous provider).
  while (!pending_maps_.empty() && pending_maps_.begin()->first < frame.t_ns) {
    pending_maps_.erase(pending_maps_.begin());
    ++depth_map_stats_.pending_dropped;
  }
  if (auto pm = pending_maps_.find(frame.t_ns); pm != pending_maps_.end()) {
    SampleDepthMap(f.get(), pm->second.map, pm->second.kind, pm->second.image_size);
    pending_maps_.erase(pm);
  }
  window_.push_back(std::move(f));
  const size_t full = static_cast<size_t>(options_.window_size) + 1;

  if (!initialized_) {
    if (window_.size() == full) TryInitialize(&out);
    if (!initialized_) {
      if (window_.size() == full) Slide(decision.second_newest_is_keyframe);
      out.total_ms = MsSince(t_start);
      return out;
    }
  } else {
    AddFrameToProblem(NewestFrame(), previous);
    features_.Triangulate(CameraPosesOfWindow());
    if (options_.depth.any()) {
      RemoveDepthResiduals();
      AlignDepthAndInitialize(&out);
    }
    AddVisualResiduals();
    if (options_.depth.any()) AddDepthResiduals(&out);
    Solve(options_.max_num_iterations, true, &out);
    int in_problem = 0;
    const int outliers = RemoveOutliers(&in_problem);
    std::string failure = DetectFailure(predicted, decision.tracked);
    // The solution no longer explains most of the image: the state is wrong.
    if (failure.empty() && in_problem >= options_.min_features_for_outlier_check &&
        outliers > options_.max_outlier_fraction * in_problem)
      failure = std::to_string(outliers) + " of " + std::to_string(in_problem) +
                " features became outliers after the solve (> max_outlier_fraction)";
    if (!failure.empty()) {
      out.failure = true;
      out.failure_reason = failure;
      out.state = StateOf(*NewestFrame());
      ++num_failures_;
      ResetState();
      // The IMU prediction from the last good state carries the world frame over the gap.
      if (options_.max_bridge_s > 0.0) {
        bridge_ = predicted;
        bridge_t_ns_ = bridge_start_ns_ = t_ns;
      }
      out.total_ms = MsSince(t_start);
      return out;
    }
  }
  out.initialized = true;
  out.state = StateOf(*NewestFrame());
  MonitorImuConsistency(&out);
  out.features_in_problem = 0;
  for (const auto& [id, feat] : features_.features())
    if (feat.in_problem) ++out.features_in_problem;
  const auto t_marg = std::chrono::steady_clock::now();
  if (window_.size() == full) Slide(decision.second_newest_is_keyframe);
  out.num_imu_repropagations = RepropagateIfNeeded();
  out.marginalization_ms = MsSince(t_marg);
  out.total_ms = MsSince(t_start);
  return out;
}

void SlidingWindowEstimator::TryInitialize(EstimatorFrameOutput* out) {
  // As VINS-Mono: at most one attempt per kInitAttemptPeriodNs of sequence.
  if (last_init_attempt_ns_ != 0 &&
      window_.back()->t_ns - last_init_attempt_ns_ < kInitAttemptPeriodNs)
    return;
  last_init_attempt_ns_ = window_.back()->t_ns;
  if (options_.reinit_from_bridge && window_.front()->bridged && InitializeFromBridge(out))
    return;
  std::vector<double> bridged_speeds;
  if (window_.front()->bridged)
    for (const auto& f : window_) bridged_speeds.push_back(f->bridged->v_w.norm());
  std::vector<InitFrame> frames;
  for (const auto& f : window_) {
    InitFrame in;
    in.t_ns = f->t_ns;
    in.imu_from_prev = f->imu;
    for (const auto& [id, feat] : features_.features())
      if (const FeatureObservation* o = feat.Find(f->id)) in.features[id] = o->point;
    frames.push_back(std::move(in));
  }
  const InitResult result = initialize_(frames, PoseOf(T_b_c_));
  if (!result.success) {
    out->init_failure_reason = result.failure_reason;
    return;
  }
  if (result.states.size() != window_.size()) {
    out->init_failure_reason = "initializer returned " + std::to_string(result.states.size()) +
                               " states for " + std::to_string(window_.size()) + " frames";
    return;
  }
  for (size_t k = 0; k < window_.size(); ++k) SetState(result.states[k], window_[k].get());
  std::map<int64_t, Eigen::Vector3d> points_w = result.points_w;
  if (window_.front()->bridged) {
    AlignToBridge(&points_w);
    out->world_bridged = true;
    out->reinit_scale_ratio = ScaleRatioToBridge(bridged_speeds);
  }
  bridge_.reset();
  for (auto& f : window_) f->bridged.reset();
  RepropagateAll();  // preintegrations about the initialized biases
  // Depths: from the initializer's points where given, else triangulated.
  const CameraPoses poses = CameraPosesOfWindow();
  for (auto& [id, feat] : features_.features()) {
    feat.has_depth = false;
    feat.depth_from_mde = false;
    feat.in_problem = false;
    for (auto& o : feat.observations) o.residual = nullptr;
    const auto p = points_w.find(id);
    if (p == points_w.end()) continue;
    const Eigen::Vector3d p_c = poses.at(feat.anchor_frame()).inverse() * p->second;
    if (p_c.z() > options_.features.min_depth_m) {
      feat.inv_depth[0] = 1.0 / p_c.z();
      feat.has_depth = true;
    }
  }
  features_.Triangulate(poses);
  StartTracking(0.0, out);
}

void SlidingWindowEstimator::RepropagateAll() {
  for (size_t k = 1; k < window_.size(); ++k) {
    const ImuState s = StateOf(*window_[k - 1]);
    window_[k]->imu->Repropagate(s.ba, s.bg);
  }
}

void SlidingWindowEstimator::StartTracking(double velocity_sigma, EstimatorFrameOutput* out) {
  initialized_ = true;
  ++num_initializations_;
  out->just_initialized = true;
  BuildProblem(velocity_sigma);
  Solve(options_.max_num_iterations, true, out);
  int in_problem = 0;
  RemoveOutliers(&in_problem);
}

bool SlidingWindowEstimator::InitializeFromBridge(EstimatorFrameOutput* out) {
  std::vector<double> bridged_speeds;
  for (auto& f : window_) {
    SetState(*f->bridged, f.get());
    bridged_speeds.push_back(f->bridged->v_w.norm());
  }
  RepropagateAll();
  for (auto& [id, feat] : features_.features()) {
    feat.has_depth = false;
    feat.depth_from_mde = false;
    feat.in_problem = false;
    for (auto& o : feat.observations) o.residual = nullptr;
  }
  const int triangulated = features_.Triangulate(CameraPosesOfWindow());
  if (triangulated < options_.min_features_for_outlier_check) {
    out->init_failure_reason = "bridged re-initialization: " + std::to_string(triangulated) +
                               " features triangulated from the bridged poses, need " +
                               std::to_string(options_.min_features_for_outlier_check);
    for (auto& [id, feat] : features_.features()) feat.has_depth = false;
    return false;
  }
  const double age_s = (window_.front()->t_ns - bridge_start_ns_) * 1e-9;
  const double velocity_sigma =
      options_.bridge_velocity_sigma_mps + options_.bridge_velocity_sigma_growth * age_s;
  bridge_.reset();
  for (auto& f : window_) f->bridged.reset();
  out->world_bridged = true;
  out->initialized_from_bridge = true;
  StartTracking(velocity_sigma, out);
  out->reinit_scale_ratio = ScaleRatioToBridge(bridged_speeds);
  return true;
}

double SlidingWindowEstimator::ScaleRatioToBridge(const std::vector<double>& bridged_speeds) const {
  if (bridged_speeds.size() != window_.size()) return 0.0;
  double bridged = 0.0, now = 0.0;
  for (size_t k = 0; k < window_.size(); ++k) {
    bridged += bridged_speeds[k];
    now += StateOf(*window_[k]).v_w.norm();
  }
  return bridged > 0.05 * window_.size() ? now / bridged : 0.0;
}

void SlidingWindowEstimator::PropagateBridge(int64_t t_ns) {
  if (static_cast<double>(t_ns - bridge_start_ns_) > options_.max_bridge_s * 1e9) {
    bridge_.reset();  // too long to dead-reckon: the next initialization starts a fresh world
    return;
  }
  if (t_ns <= bridge_t_ns_) return;
  const ImuPreintegration pre = IntegrateImuInterval(ImuBetween(bridge_t_ns_, t_ns), bridge_t_ns_,
                                                     t_ns, options_.imu, bridge_->ba, bridge_->bg);
  bridge_ = pre.Predict(*bridge_);
  bridge_t_ns_ = t_ns;
}

void SlidingWindowEstimator::AlignToBridge(std::map<int64_t, Eigen::Vector3d>* points_w) {
  // Both worlds are gravity-aligned (z up), so they differ by a yaw and a translation: take
  // them from the oldest window frame, whose bridge state is the least drifted.
  const Frame& f0 = *window_.front();
  const ImuState s0 = StateOf(f0);
  const Eigen::Matrix3d R =
      f0.bridged->q_w_b.toRotationMatrix() * s0.q_w_b.toRotationMatrix().transpose();
  const double yaw = std::atan2(R(1, 0) - R(0, 1), R(0, 0) + R(1, 1));  // closest z rotation
  const Eigen::Quaterniond q_yaw(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p_new0 = s0.p_w_b, p_old0 = f0.bridged->p_w_b;
  auto move = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return q_yaw * (p - p_new0) + p_old0;
  };
  for (auto& f : window_) {
    ImuState s = StateOf(*f);
    s.p_w_b = move(s.p_w_b);
    s.q_w_b = (q_yaw * s.q_w_b).normalized();
    s.v_w = q_yaw * s.v_w;
    SetState(s, f.get());
  }
  for (auto& [id, p] : *points_w) p = move(p);
}

void SlidingWindowEstimator::ResetState() {
  problem_.reset();
  priors_.clear();
  ordinal_residuals_.clear();
  alignment_.Reset();  // the new window may have another scale
  window_.clear();
  frames_by_id_.clear();
  features_.Clear();
  initialized_ = false;
  imu_chi2_streak_ = 0;
  imu_chi2_history_.clear();  // a new window settles to its own level
  // A failure may come from a wrong calibration estimate: start again from the configured one.
  SetPose(options_.T_b_c, T_b_c_);
  td_[0] = options_.td_s;
}

void SlidingWindowEstimator::BuildProblem(double velocity_sigma) {
  ceres::Problem::Options po;
  // Fast removal keeps each block's residuals in a hash set, and RemoveParameterBlock then
  // removes them in hash (address) order, which reorders the program and so the sums of
  // every later solve: runs would not repeat. The plain scan is deterministic and costs
  // little at this size (docs/backend.md, "Determinism").
  po.enable_fast_removal = false;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(po);
  priors_.clear();
  ordinal_residuals_.clear();
  for (auto& [id, feat] : features_.features()) feat.depth_residual = nullptr;
  problem_->AddParameterBlock(T_b_c_, 7, &pose_manifold_);
  if (!options_.estimate_extrinsic) {
    problem_->SetParameterBlockConstant(T_b_c_);
  } else {
    // The configured extrinsic and its uncertainty.
    double configured[7];
    SetPose(options_.T_b_c, configured);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 6);
    J.block<3, 3>(0, 0).diagonal().setConstant(1.0 / options_.extrinsic_prior_sigma_m);
    J.block<3, 3>(3, 3).diagonal().setConstant(180.0 / M_PI / options_.extrinsic_prior_sigma_deg);
    AddLinearPrior(T_b_c_, BlockChart::Pose(), "extrinsic_prior", configured, J);
  }
  if (options_.estimate_td) {
    problem_->AddParameterBlock(td_, 1);
    problem_->SetParameterLowerBound(td_, 0, -options_.max_abs_td_s);
    problem_->SetParameterUpperBound(td_, 0, options_.max_abs_td_s);
  }
  Frame* prev = nullptr;
  for (auto& f : window_) {
    f->in_problem = false;
    AddFrameToProblem(f.get(), prev);
    prev = f.get();
  }
  AddGaugePrior(window_.front().get(), velocity_sigma);
  AddVisualResiduals();
}

void SlidingWindowEstimator::AddFrameToProblem(Frame* frame, Frame* previous) {
  problem_->AddParameterBlock(frame->pose, 7, &pose_manifold_);
  problem_->AddParameterBlock(frame->speed_bias, 9);
  frame->in_problem = true;
  if (previous && previous->in_problem && frame->imu)
    problem_->AddResidualBlock(NewImuFactor(*frame), nullptr, previous->pose,
                               previous->speed_bias, frame->pose, frame->speed_bias);
}

void SlidingWindowEstimator::AddGaugePrior(Frame* frame, double velocity_sigma) {
  // Position and yaw of the first frame are unobservable; pin them with a
  // stiff linear prior (1 mm, 1 mrad) that later marginalization absorbs.
  const double w = 1e3;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(4, 6);
  J.block<3, 3>(0, 0) = w * Eigen::Matrix3d::Identity();
  // World yaw of a right perturbation δθ: e_z · (R δθ) = (R^T e_z) · δθ.
  const Eigen::Matrix3d R = PoseOf(frame->pose).rotation();
  J.block<1, 3>(3, 3) = w * (R.transpose() * Eigen::Vector3d::UnitZ()).transpose();
  priors_.push_back(AddLinearPrior(frame->pose, BlockChart::Pose(), "gauge_pose", frame->pose, J));
  // Accelerometer bias and tilt are nearly interchangeable over a short window
  // (a tilt error of b/g rad mimics a bias b); a prior around the initial
  // biases keeps the first solves from trading one for the other.
  // After a bridged re-initialization the velocity is known too: it carries the scale.
  const int v_rows = velocity_sigma > 0.0 ? 3 : 0;
  Eigen::MatrixXd Jb = Eigen::MatrixXd::Zero(6 + v_rows, 9);
  Jb.block<3, 3>(0, 3).diagonal().setConstant(1.0 / options_.initial_accel_bias_sigma);
  Jb.block<3, 3>(3, 6).diagonal().setConstant(1.0 / options_.initial_gyro_bias_sigma);
  if (v_rows > 0) Jb.block<3, 3>(6, 0).diagonal().setConstant(1.0 / velocity_sigma);
  priors_.push_back(AddLinearPrior(frame->speed_bias, BlockChart::Euclidean(9), "initial_bias",
                                   frame->speed_bias, Jb));
}

ceres::ResidualBlockId SlidingWindowEstimator::AddLinearPrior(double* block, BlockChart chart,
                                                              const char* name,
                                                              const double* x0,
                                                              const Eigen::MatrixXd& J) {
  // r = J (x ⊟ x0), in the right chart of every linear prior here (marginalization.h).
  LinearizedPrior prior;
  prior.blocks = {block};
  prior.names = {name};
  prior.charts = {chart};
  prior.x0 = {Eigen::Map<const Eigen::VectorXd>(x0, chart.AmbientSize())};
  prior.J = J;
  prior.r = Eigen::VectorXd::Zero(J.rows());
  return problem_->AddResidualBlock(new MarginalizationPriorFactor(prior), nullptr, block);
}

void SlidingWindowEstimator::AddVisualResiduals() {
  ReprojectionParams params;
  params.focal_length_px = options_.focal_length_px;
  params.pixel_sigma_px = options_.pixel_sigma_px;
  params.min_depth_m = options_.features.min_depth_m;
  for (auto& [id, feat] : features_.features()) {
    if (!feat.has_depth || feat.observations.size() < 2) continue;
    if (!feat.in_problem) {
      problem_->AddParameterBlock(feat.inv_depth, 1);
      feat.in_problem = true;
    }
    Frame* anchor = frames_by_id_.at(feat.anchor_frame());
    const Eigen::Vector2d pts_i = feat.observations.front().point.head<2>();
    for (size_t k = 1; k < feat.observations.size(); ++k) {
      FeatureObservation& o = feat.observations[k];
      if (o.residual) continue;
      Frame* fj = frames_by_id_.at(o.frame_id);
      if (options_.estimate_td) {
        const FeatureObservation& a = feat.observations.front();
        o.residual = problem_->AddResidualBlock(
            new ReprojectionTdFactor(TimedObservation{pts_i, a.velocity, a.td_meas},
                                     TimedObservation{o.point.head<2>(), o.velocity, o.td_meas},
                                     params),
            &huber_, anchor->pose, fj->pose, T_b_c_, feat.inv_depth, td_);
      } else {
        o.residual = problem_->AddResidualBlock(
            new ReprojectionFactor(pts_i, o.point.head<2>(), params), &huber_, anchor->pose,
            fj->pose, T_b_c_, feat.inv_depth);
      }
    }
  }
}

void SlidingWindowEstimator::Solve(int max_iterations, bool cap_time,
                                   EstimatorFrameOutput* out) {
  const auto t0 = std::chrono::steady_clock::now();
  const int dropped = DropUnevaluableFeatures();
  num_features_behind_camera_ += dropped;
  ceres::Solver::Options so;
  so.linear_solver_type =
      options_.linear_solver == "SPARSE_SCHUR" ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  so.trust_region_strategy_type = ceres::DOGLEG;
  so.max_num_iterations = max_iterations;
  // Offline the budget is iterations only, so runs repeat bit for bit (estimator_options.h).
  if (options_.realtime && cap_time) so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = options_.num_threads;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem_.get(), &summary);
  // On FAILURE Ceres leaves the parameter blocks where they were.
  const bool usable = summary.IsSolutionUsable();
  if (!usable) ++num_failed_solves_;
  if (out) {
    out->solve_ms += MsSince(t0);
    out->solver_iterations += static_cast<int>(summary.iterations.size());
    out->final_cost = summary.final_cost;
    out->features_behind_camera += dropped;
    if (!usable) {
      out->solve_failed = true;
      out->solve_message = summary.message;
    }
  }
}

int SlidingWindowEstimator::DropUnevaluableFeatures() {
  // Ceres abandons a solve whose starting point has a residual that cannot be evaluated, so
  // each such feature is found (the factor's own test: depth at or below min_depth_m in its
  // anchor or an observing camera) and removed with its residuals.
  std::vector<int64_t> bad;
  for (const auto& [id, feat] : features_.features()) {
    if (!feat.in_problem) continue;
    for (const FeatureObservation& o : feat.observations) {
      double cost = 0.0;
      if (o.residual &&
          !problem_->EvaluateResidualBlock(o.residual, false, &cost, nullptr, nullptr)) {
        bad.push_back(id);
        break;
      }
    }
  }
  for (int64_t id : bad) RemoveFeature(id);
  return static_cast<int>(bad.size());
}

void SlidingWindowEstimator::RemoveFeature(int64_t id) {
  ForgetDepthResiduals(id);
  problem_->RemoveParameterBlock(features_.features().at(id).inv_depth);
  features_.Erase(id);
}

void SlidingWindowEstimator::SolveToConvergence(int max_iterations) {
  if (!problem_) return;
  Solve(max_iterations, false, nullptr);
}

int SlidingWindowEstimator::RemoveOutliers(int* in_problem) {
  const CameraPoses poses = CameraPosesOfWindow();
  std::vector<int64_t> bad;
  *in_problem = 0;
  for (auto& [id, feat] : features_.features()) {
    if (!feat.in_problem) continue;
    ++*in_problem;
    const double e = features_.MeanReprojectionErrorPx(feat, poses);
    if (e < 0.0 || e > options_.outlier_reprojection_px) bad.push_back(id);
  }
  for (int64_t id : bad) RemoveFeature(id);
  return static_cast<int>(bad.size());
}

ceres::CostFunction* SlidingWindowEstimator::NewImuFactor(const Frame& f) const {
  if (HasImuGap(f)) return new ImuGapFactor(f.imu, options_.imu_gap_weight);
  return new ImuFactor(f.imu);
}

bool SlidingWindowEstimator::HasImuGap(const Frame& f) const {
  // Interpolation across a gap misses the motion in it by far more than the preintegrated
  // covariance says (noise densities model sensor noise, not missing samples).
  for (size_t k = 1; k < f.imu_samples.size(); ++k)
    if ((f.imu_samples[k].t_ns - f.imu_samples[k - 1].t_ns) * 1e-9 > options_.max_imu_gap_s)
      return true;
  return false;
}

double SlidingWindowEstimator::MeanImuChi2() const {
  double sum = 0.0;
  int n = 0;
  for (size_t k = 1; k < window_.size(); ++k) {
    const Frame& prev = *window_[k - 1];
    const Frame& cur = *window_[k];
    if (!cur.imu || HasImuGap(cur)) continue;
    const ImuFactor factor(cur.imu);
    const double* params[4] = {prev.pose, prev.speed_bias, cur.pose, cur.speed_bias};
    Eigen::Matrix<double, 15, 1> r;
    if (!factor.Evaluate(params, r.data(), nullptr) || !r.allFinite()) continue;
    sum += r.squaredNorm();
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

void SlidingWindowEstimator::MonitorImuConsistency(EstimatorFrameOutput* out) {
  if (!(options_.imu_inconsistency_ratio > 0.0)) return;
  const double chi2 = MeanImuChi2();
  out->imu_chi2_mean = chi2;
  if (!(chi2 > 0.0)) return;
  // The reference is this run's own level: the posterior IMU residual depends on how much of
  // it the states absorb and on how right the noise densities are, so no absolute chi^2 level
  // means "inconsistent" on every sensor. Median of the last kHistory settled frames.
  constexpr size_t kHistory = 200, kMinHistory = 50;
  if (imu_chi2_history_.size() >= kMinHistory) {
    std::vector<double>& v = imu_chi2_scratch_;  // reused: no allocation per frame
    v.assign(imu_chi2_history_.begin(), imu_chi2_history_.end());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    out->imu_chi2_reference = v[v.size() / 2];
    // An absolute floor of 1 keeps a tiny reference from flagging small fluctuations.
    if (chi2 > std::max(1.0, options_.imu_inconsistency_ratio * out->imu_chi2_reference)) {
      if (++imu_chi2_streak_ == options_.imu_inconsistency_frames) {  // once per episode
        out->imu_inconsistent = true;
        ++num_imu_inconsistencies_;
      }
      return;  // an episode's values stay out of the reference
    }
  }
  imu_chi2_streak_ = 0;
  imu_chi2_history_.push_back(chi2);
  if (imu_chi2_history_.size() > kHistory) imu_chi2_history_.pop_front();
}

std::string SlidingWindowEstimator::DetectFailure(const ImuState& predicted, int tracked) const {
  std::ostringstream os;
  const ImuState s = StateOf(*NewestFrame());
  // Across an IMU gap the prediction is no reference for the jump checks.
  const bool gap = HasImuGap(*NewestFrame());
  if (!s.p_w_b.allFinite() || !s.q_w_b.coeffs().allFinite() || !s.v_w.allFinite() ||
      !s.ba.allFinite() || !s.bg.allFinite())
    os << "the newest state is not finite";
  else if (s.ba.norm() > options_.max_accel_bias)
    os << "accelerometer bias " << s.ba.norm() << " m/s^2 > max_accel_bias";
  else if (s.bg.norm() > options_.max_gyro_bias)
    os << "gyroscope bias " << s.bg.norm() << " rad/s > max_gyro_bias";
  else if (!gap && (s.p_w_b - predicted.p_w_b).norm() > options_.max_position_jump_m)
    os << "position jumped " << (s.p_w_b - predicted.p_w_b).norm()
       << " m from the IMU prediction (> max_position_jump_m)";
  else if (!gap && (s.v_w - predicted.v_w).norm() > options_.max_velocity_jump_mps)
    os << "velocity jumped " << (s.v_w - predicted.v_w).norm()
       << " m/s from the IMU prediction (> max_velocity_jump_mps)";
  else if (!gap && predicted.q_w_b.angularDistance(s.q_w_b) * 180.0 / M_PI >
                       options_.max_rotation_jump_deg)
    os << "rotation jumped " << predicted.q_w_b.angularDistance(s.q_w_b) * 180.0 / M_PI
       << " deg from the IMU prediction (> max_rotation_jump_deg)";
  else if (tracked < options_.min_tracked_features)  // opt-in, off by default
    os << "only " << tracked << " tracked features (min_tracked_features "
       << options_.min_tracked_features << ")";
  return os.str();
}

void SlidingWindowEstimator::Slide(bool second_newest_is_keyframe) {
  if (second_newest_is_keyframe) MarginalizeOldest();
  else DropSecondNewest();
}

void SlidingWindowEstimator::Marginalize(
    const std::vector<double*>& blocks,
    const std::function<bool(ceres::ResidualBlockId)>& include) {
  // The residuals to fold, in the problem's own order (set by the sequence of additions and
  // removals), not by address or hash: the sums, hence the prior, must not depend on where the
  // allocator put the blocks. One pass over the problem (no fast-removal index, see
  // BuildProblem).
  const std::set<const double*> removed(blocks.begin(), blocks.end());
  std::vector<ceres::ResidualBlockId> all, ordered;
  problem_->GetResidualBlocks(&all);
  std::vector<double*> pb;
  for (ceres::ResidualBlockId id : all) {
    problem_->GetParameterBlocksForResidualBlock(id, &pb);
    if (std::any_of(pb.begin(), pb.end(), [&](double* b) { return removed.count(b) > 0; }) &&
        include(id))
      ordered.push_back(id);
  }
  if (ordered.empty()) return;
  const std::set<ceres::ResidualBlockId> residuals(ordered.begin(), ordered.end());
  Marginalizer marg;
  std::set<const double*> declared;
  for (ceres::ResidualBlockId id : ordered) {
    problem_->GetParameterBlocksForResidualBlock(id, &pb);
    for (double* b : pb) {
      if (!declared.insert(b).second) continue;
      const int size = problem_->ParameterBlockSize(b);
      marg.AddParameterBlock(b, size == 7 ? BlockChart::Pose() : BlockChart::Euclidean(size));
    }
    marg.AddResidualBlock(problem_->GetCostFunctionForResidualBlock(id),
                          problem_->GetLossFunctionForResidualBlock(id), pb);
  }
  bool any = false;
  for (double* b : blocks)
    if (declared.count(b)) {
      marg.MarginalizeBlock(b);
      any = true;
    }
  if (!any) return;
  const MarginalizationResult result = marg.Marginalize();
  // The folded priors disappear with the blocks; forget them.
  priors_.erase(std::remove_if(priors_.begin(), priors_.end(),
                               [&](ceres::ResidualBlockId id) { return residuals.count(id); }),
                priors_.end());
  for (double* b : blocks)
    if (problem_->HasParameterBlock(b)) problem_->RemoveParameterBlock(b);
  // Any folded residual not touching a removed block (none by construction) would double count.
  if (use_prior_ && result.prior.Rank() > 0) {
    priors_.push_back(problem_->AddResidualBlock(new MarginalizationPriorFactor(result.prior),
                                                 nullptr, result.prior.blocks));
  }
}

void SlidingWindowEstimator::MarginalizeOldest() {
  Frame* oldest = window_.front().get();
  if (initialized_ && problem_) {
    std::vector<double*> blocks = {oldest->pose, oldest->speed_bias};
    std::vector<int64_t> anchored;
    for (auto& [id, feat] : features_.features())
      if (feat.in_problem && feat.anchor_frame() == oldest->id) {
        blocks.push_back(feat.inv_depth);
        anchored.push_back(id);
      }
    Marginalize(blocks, [](ceres::ResidualBlockId) { return true; });
    // Marginalize() removed the blocks (and their residuals, the depth priors included).
    for (int64_t id : anchored) {
      features_.features().at(id).in_problem = false;
      ForgetDepthResiduals(id);
    }
  }
  features_.RemoveFrame(oldest->id, CameraPosesOfWindow());
  frames_by_id_.erase(oldest->id);
  window_.pop_front();
  // The new oldest frame has no IMU factor before it.
  window_.front()->imu.reset();
  window_.front()->imu_samples.clear();
}

void SlidingWindowEstimator::DropSecondNewest() {
  const size_t n = window_.size();
  Frame* prev = window_[n - 3].get();
  Frame* second = window_[n - 2].get();
  Frame* newest = window_[n - 1].get();
  if (initialized_ && problem_) {
    // Features anchored at the dropped frame lose their only residuals.
    for (auto& [id, feat] : features_.features())
      if (feat.in_problem && feat.anchor_frame() == second->id) {
        ForgetDepthResiduals(id);
        problem_->RemoveParameterBlock(feat.inv_depth);
        feat.in_problem = false;
      }
    // Keep only the prior's information about the dropped frame (its IMU
    // information moves into the merged preintegration below).
    const std::set<ceres::ResidualBlockId> priors(priors_.begin(), priors_.end());
    Marginalize({second->pose, second->speed_bias},
                [&](ceres::ResidualBlockId id) { return priors.count(id) > 0; });
    for (double* b : {second->pose, second->speed_bias})
      if (problem_->HasParameterBlock(b)) problem_->RemoveParameterBlock(b);
  }
  features_.RemoveFrame(second->id, CameraPosesOfWindow());
  // Merge the IMU samples: the two intervals share the boundary sample region.
  std::vector<ImuSample> merged = second->imu_samples;
  for (const ImuSample& s : newest->imu_samples)
    if (merged.empty() || s.t_ns > merged.back().t_ns) merged.push_back(s);
  newest->imu_samples = std::move(merged);
  const ImuState s_prev = StateOf(*prev);
  newest->imu = std::make_shared<ImuPreintegration>(IntegrateImuInterval(
      newest->imu_samples, prev->t_ns, newest->t_ns, options_.imu, s_prev.ba, s_prev.bg));
  if (initialized_ && problem_)
    problem_->AddResidualBlock(NewImuFactor(*newest), nullptr, prev->pose, prev->speed_bias,
                               newest->pose, newest->speed_bias);
  frames_by_id_.erase(second->id);
  window_.erase(window_.end() - 2);
}

int SlidingWindowEstimator::RepropagateIfNeeded() {
  int count = 0;
  for (size_t k = 1; k < window_.size(); ++k) {
    const ImuState s = StateOf(*window_[k - 1]);
    ImuPreintegration* pre = window_[k]->imu.get();
    if (pre && pre->NeedsRepropagation(s.ba, s.bg)) {
      pre->Repropagate(s.ba, s.bg);
      ++count;
    }
  }
  return count;
}

}  // namespace mdevio::backend
