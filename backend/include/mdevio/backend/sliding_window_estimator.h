// The sliding-window visual-inertial smoother (the VINS-Mono-class baseline).
//
// State: window_size keyframes plus the newest frame, each with a pose block
// [p q] (T_w_b, 7) and a speed-bias block [v ba bg] (9); one extrinsic block
// T_b_c (7, constant unless estimate_extrinsic); one inverse-depth block per
// feature with depth, in its anchor camera (feature_manager.h).
//
// One ceres::Problem lives across frames: each frame adds its blocks, its IMU
// factor and the new reprojection factors, the solver warm-starts from the
// previous solution (the new frame from the IMU prediction), and marginalized
// blocks are removed (RemoveParameterBlock also removes their residuals).
// Block addresses never move: frames live in unique_ptrs, features in a map.
//
// Marginalization (VINS-Mono's rule, see docs/backend.md):
//  - the second-newest frame is a keyframe: the oldest frame, with the
//    features anchored in it, is Schur-complemented into the prior (every
//    residual touching them: IMU, reprojection, the previous prior);
//  - otherwise the second-newest frame's visual measurements are dropped, its
//    pose and speed-bias are marginalized out of the prior only, and its IMU
//    samples are merged into the preintegration of the newest frame.
// Until the first marginalization, a gauge prior (position and yaw of the
// oldest frame) holds the unobservable directions; it is then folded into
// the marginalization prior like any other residual.
//
// Thread safety: none; one thread feeds ProcessImu / ProcessFrame.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>
#include <ceres/loss_function.h>
#include <opencv2/core.hpp>
#include <ceres/problem.h>

#include "mdevio/backend/estimator_options.h"
#include "mdevio/backend/feature_manager.h"
#include "mdevio/backend/initializer.h"
#include "mdevio/depth/affine_alignment.h"
#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/factors/marginalization.h"
#include "mdevio/factors/pose_manifold.h"
#include "mdevio/frontend/depth_map.h"
#include "mdevio/frontend/feature_frame.h"

namespace mdevio::backend {

// Initialization hook: same contract as VisualInertialInitializer::Initialize
// (states per frame in the gravity-aligned world frame, one per InitFrame).
using InitializeFn =
    std::function<InitResult(const std::vector<InitFrame>&, const Eigen::Isometry3d& T_b_c)>;

// One frame's state as the estimator currently holds it.
struct WindowFrameState {
  int64_t t_ns = 0;
  ImuState state;
};

// What ProcessFrame() reports about the frame just processed.
struct EstimatorFrameOutput {
  int64_t t_ns = 0;                 // IMU clock (image stamp + td)
  bool initialized = false;         // pose below is meaningful
  bool just_initialized = false;    // initialization succeeded on this frame
  ImuState state;                   // newest frame after the solve
  bool keyframe = false;            // the second-newest frame was kept as keyframe
  double average_parallax_px = 0.0;
  int tracked_features = 0;         // features of this frame seen in earlier frames
  int features_in_problem = 0;
  int num_imu_repropagations = 0;
  bool failure = false;             // failure detected: the estimator was reset
  std::string failure_reason;
  // Re-initialized on this frame in the world frame of before the failure (the gap bridged
  // by the IMU, EstimatorOptions::max_bridge_s); false on a fresh world frame.
  bool world_bridged = false;
  bool initialized_from_bridge = false;  // ... starting from the bridge states themselves
  // Scale jump at a bridged re-initialization: mean speed of the new window over the mean
  // speed of the IMU bridge at the same frames (1: the scale carried over; 0: not measured,
  // no bridge or the bridge below 0.05 m/s).
  double reinit_scale_ratio = 0.0;
  double td_s = 0.0;                // time offset in use (the estimate, with estimate_td)
  std::string init_failure_reason;  // last initialization attempt, when it failed
  double solve_ms = 0.0, marginalization_ms = 0.0, total_ms = 0.0;
  int solver_iterations = 0;
  double final_cost = 0.0;
  // Features dropped before a solve because a residual could not be evaluated at the current
  // state (a point at or behind one of its cameras, FeatureManagerOptions::min_depth_m).
  int features_behind_camera = 0;
  // Ceres returned no usable solution (a solve of this frame): the state stays where the solve
  // started (the IMU prediction for the newest frame); solve_message says why.
  bool solve_failed = false;
  std::string solve_message;
  // IMU consistency monitor (EstimatorOptions::imu_inconsistency_ratio): the mean whitened
  // squared residual per IMU factor of the window after this solve (0 when not computed), the
  // run's reference level (median of recent frames; 0 while it settles), and true on the frame
  // where the value has been above ratio x reference for imu_inconsistency_frames frames.
  double imu_chi2_mean = 0.0;
  double imu_chi2_reference = 0.0;
  bool imu_inconsistent = false;

  // Depth priors (EstimatorOptions::depth), as used in this frame's solve.
  bool alignment_valid = false;      // an affine alignment (s, t) is in use
  double alignment_s = 0.0, alignment_t = 0.0;
  int alignment_correspondences = 0, alignment_inliers = 0;
  std::string alignment_refused;     // why this frame's fit was refused (EMA state kept)
  int mdi_initialized = 0;           // features given their depth by MDI
  int depth_priors = 0;              // r_D residuals
  int depth_gated_out = 0;           // features with a network value whose prior the gate dropped
  int depth_disagreeing = 0;         // ... dropped because the geometry says otherwise
  int depth_geometry_sufficient = 0;  // ... dropped: the reprojections carry more than w_D w_gate
  int ordinal_priors = 0;            // r_O residuals
  int window_frames_with_map = 0;
};

// Totals over a run of the IMU samples ProcessImu saw (EstimatorOptions, "IMU input checks").
struct ImuInputStats {
  int64_t accepted = 0;
  int64_t non_finite = 0;      // dropped: a NaN or Inf reading
  int64_t non_increasing = 0;  // dropped: stamp at or before the previous accepted one
  int64_t gaps = 0;            // intervals longer than max_imu_gap_s
  double longest_gap_s = 0.0;
  int64_t saturated = 0;       // at or beyond acc_range_mps2 / gyr_range_radps (used)
};

// Totals over a run of how depth maps reached the estimator.
struct DepthMapStats {
  int64_t attached = 0;   // sampled into a window frame
  int64_t too_late = 0;   // arrived after their frame had left the window (unused)
  int64_t pending_dropped = 0;  // arrived before their frame, which never came
};

class SlidingWindowEstimator {
 public:
  // init: the initializer; empty means VisualInertialInitializer with init_options.
  SlidingWindowEstimator(const EstimatorOptions& options, const InitializerOptions& init_options,
                         InitializeFn init = {});
  ~SlidingWindowEstimator();
  SlidingWindowEstimator(const SlidingWindowEstimator&) = delete;
  SlidingWindowEstimator& operator=(const SlidingWindowEstimator&) = delete;

  // IMU samples in time order (IMU clock); they must cover each frame's time. Returns false
  // (and counts it in imu_input_stats()) for a sample that is dropped: non-finite, or not after
  // the previous accepted sample.
  bool ProcessImu(const ImuSample& sample);
  const ImuInputStats& imu_input_stats() const { return imu_stats_; }
  // Throws std::runtime_error if IMU samples do not cover the frame time.
  EstimatorFrameOutput ProcessFrame(const FeatureFrame& frame);

  bool initialized() const { return initialized_; }
  int num_initializations() const { return num_initializations_; }
  int num_failures() const { return num_failures_; }
  // Episodes of the IMU consistency monitor (EstimatorFrameOutput::imu_inconsistent).
  int num_imu_inconsistencies() const { return num_imu_inconsistencies_; }
  int num_failed_solves() const { return num_failed_solves_; }
  int num_features_behind_camera() const { return num_features_behind_camera_; }
  std::vector<WindowFrameState> WindowStates() const;
  const FeatureManager& feature_manager() const { return features_; }
  Eigen::Isometry3d T_b_c() const;
  double td_s() const { return td_[0]; }  // IMU time = image time + td
  // The depth map of the frame whose FeatureFrame::t_ns is image_t_ns (the depth worker's result
  // for it), before or after that frame's ProcessFrame. map: CV_32FC1 of `kind`, any size with
  // the image's aspect ratio; image_size: the tracked image's size. The network's values at the
  // frame's features are sampled and kept with their observations (feature_manager.h).
  // Returns false when the frame has already left the window (the map is then unused). Throws
  // std::invalid_argument for an empty or malformed map.
  bool AddDepthMap(int64_t image_t_ns, const cv::Mat& map, DepthKind kind,
                   const cv::Size& image_size);
  const DepthMapStats& depth_map_stats() const { return depth_map_stats_; }
  const depth::AffineAlignment& alignment() const { return alignment_; }
  // Solves the current problem again (tests: a converged solve of the same window).
  void SolveToConvergence(int max_iterations);
  // Tests: with false, marginalization removes blocks but adds no prior.
  void set_use_marginalization_prior(bool use) { use_prior_ = use; }

 private:
  struct Frame;
  Frame* NewestFrame() const { return window_.back().get(); }
  std::vector<ImuSample> ImuBetween(int64_t t0_ns, int64_t t1_ns) const;
  void TryInitialize(EstimatorFrameOutput* out);
  // Carries the bridge state (the last good state, IMU-propagated) to t_ns.
  void PropagateBridge(int64_t t_ns);
  // Moves the freshly initialized window into the bridged world frame (yaw + translation).
  void AlignToBridge(std::map<int64_t, Eigen::Vector3d>* points_w);
  void ResetState();
  void BuildProblem(double velocity_sigma = 0.0);
  void AddFrameToProblem(Frame* frame, Frame* previous);
  void AddVisualResiduals();
  // velocity_sigma > 0 also holds the frame's velocity (bridged re-initialization).
  void AddGaugePrior(Frame* frame, double velocity_sigma = 0.0);
  // A prior r = J (x ⊟ x0) on one block (marginalization_prior_factor.h).
  ceres::ResidualBlockId AddLinearPrior(double* block, BlockChart chart, const char* name,
                                        const double* x0, const Eigen::MatrixXd& J);
  // Preintegrations about the biases of the frames before them.
  void RepropagateAll();
  // After a (re-)initialization set the window's states and depths: the first solve.
  void StartTracking(double velocity_sigma, EstimatorFrameOutput* out);
  // Removes a feature and its inverse-depth block (with its residuals).
  void RemoveFeature(int64_t id);
  // Re-initialization from the IMU bridge (EstimatorOptions::reinit_from_bridge); false when
  // too few features triangulate from the bridged poses.
  bool InitializeFromBridge(EstimatorFrameOutput* out);
  // Mean speed of the window over the mean bridged speed (EstimatorFrameOutput).
  double ScaleRatioToBridge(const std::vector<double>& bridged_speeds) const;
  // Drops the features whose residuals cannot be evaluated, then solves; the wall-clock cap
  // applies only with EstimatorOptions::realtime and cap_time.
  void Solve(int max_iterations, bool cap_time, EstimatorFrameOutput* out);
  // Returns the number of features removed (see EstimatorFrameOutput::features_behind_camera).
  int DropUnevaluableFeatures();
  // Returns the number removed; *in_problem: features in the problem before.
  int RemoveOutliers(int* in_problem);
  std::string DetectFailure(const ImuState& predicted, int tracked) const;
  // Mean whitened squared residual of the window's IMU factors (gap intervals left out); 0
  // without one.
  double MeanImuChi2() const;
  void MonitorImuConsistency(EstimatorFrameOutput* out);
  // The frame's IMU samples (from the previous frame) have a gap longer than max_imu_gap_s.
  bool HasImuGap(const Frame& f) const;
  // The IMU factor from the previous frame to f (ImuGapFactor across a gap).
  ceres::CostFunction* NewImuFactor(const Frame& f) const;
  void Slide(bool second_newest_is_keyframe);
  void MarginalizeOldest();
  void DropSecondNewest();
  // Folds the residuals accepted by `include` that touch `blocks` into a new prior.
  void Marginalize(const std::vector<double*>& blocks,
                   const std::function<bool(ceres::ResidualBlockId)>& include);
  int RepropagateIfNeeded();
  // Depth priors (depth_prior_options.h). Samples the network at frame f's observations.
  void SampleDepthMap(Frame* f, const cv::Mat& map, DepthKind kind, const cv::Size& image_size);
  // Cosine of the angle spanned by a feature's rays (anchor and newest observation).
  static double RaySpanCos(const Feature& f, const CameraPoses& poses);
  // Information on the feature's inverse depth from its reprojection residuals (whitened, poses
  // held fixed): sum over non-anchor observations of |d pi / d lambda|^2 (f / sigma_px)^2.
  double InverseDepthInformation(const Feature& f, const CameraPoses& poses) const;
  // The (s, t) that aligns frame f's map; false when there is none yet.
  bool FrameAffine(const Frame& f, double* s, double* t) const;
  // s d + t of an observation's network value in its frame's alignment; NaN when unavailable.
  double AlignedValue(const FeatureObservation& o) const;
  // The aligned predictions of a track's observations, each carried along its ray into the
  // anchor camera (so that their spread measures the network, not the motion): the variance
  // gate's input (eq. 2).
  void CarriedPredictions(const Feature& f, const CameraPoses& poses,
                          std::vector<double>* carried) const;
  // Affine alignment over the window, then MDI for features triangulation could not place.
  void AlignDepthAndInitialize(EstimatorFrameOutput* out);
  // r_D for gated features and r_O for selected pairs (after the previous frame's are removed).
  void AddDepthResiduals(EstimatorFrameOutput* out);
  void RemoveDepthResiduals();
  // A feature's inverse-depth block left the problem: its depth residuals went with it.
  void ForgetDepthResiduals(int64_t feature_id);
  CameraPoses CameraPosesOfWindow() const;
  static ImuState StateOf(const Frame& f);
  static void SetState(const ImuState& s, Frame* f);

  EstimatorOptions options_;
  InitializeFn initialize_;
  FeatureManager features_;
  std::deque<ImuSample> imu_;
  ImuInputStats imu_stats_;
  std::deque<std::unique_ptr<Frame>> window_;
  std::unordered_map<int64_t, Frame*> frames_by_id_;
  int64_t next_frame_id_ = 0;
  bool initialized_ = false;
  int64_t last_init_attempt_ns_ = 0;
  int num_initializations_ = 0;
  int num_failures_ = 0;
  int num_imu_inconsistencies_ = 0;
  int imu_chi2_streak_ = 0;  // frames in a row above the monitor's threshold
  std::deque<double> imu_chi2_history_;  // recent values for the monitor's reference
  std::vector<double> imu_chi2_scratch_;  // their copy for the median
  int num_failed_solves_ = 0;
  int num_features_behind_camera_ = 0;
  bool use_prior_ = true;

  double T_b_c_[7];
  double td_[1];
  // After a failure: the last good state carried forward by the IMU (see max_bridge_s).
  std::optional<ImuState> bridge_;
  int64_t bridge_t_ns_ = 0, bridge_start_ns_ = 0;
  ceres::HuberLoss huber_;
  std::unique_ptr<ceres::HuberLoss> depth_huber_;  // on r_D (DepthPriorOptions::depth_huber)
  PoseManifold pose_manifold_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> priors_;  // marginalization and gauge priors

  depth::AffineAlignment alignment_;
  struct OrdinalResidual {
    int64_t near_id, far_id;
    ceres::ResidualBlockId id;
  };
  std::vector<OrdinalResidual> ordinal_residuals_;
  struct PendingMap {
    cv::Mat map;
    DepthKind kind;
    cv::Size image_size;
  };
  std::map<int64_t, PendingMap> pending_maps_;  // by image stamp, for frames not yet processed
  DepthMapStats depth_map_stats_;
};

}  // namespace mdevio::backend
