#include "mdevio/backend/initializer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>

#include "mdevio/backend/initial_sfm.h"
#include "mdevio/backend/visual_inertial_alignment.h"
#include "mdevio/factors/imu_factor.h"
#include "mdevio/factors/pose_manifold.h"
#include "mdevio/factors/reprojection_factor.h"

namespace mdevio::backend {
namespace {

void ValidateInput(const std::vector<InitFrame>& frames, const Eigen::Isometry3d& T_b_c) {
  const Eigen::Matrix3d R = T_b_c.linear();
  if (!T_b_c.matrix().allFinite() ||
      !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || !(R.determinant() > 0)) {
    throw std::invalid_argument(
        "VisualInertialInitializer::Initialize: T_b_c is not a finite rigid transform "
        "(rotation part must be orthonormal with determinant +1)");
  }
  for (size_t k = 0; k < frames.size(); ++k) {
    const InitFrame& f = frames[k];
    for (const auto& [id, x] : f.features) {
      if (!x.allFinite() || !(x.z() > 0.0)) {
        std::ostringstream os;
        os << "VisualInertialInitializer::Initialize: frames[" << k << "].features[" << id
           << "] = (" << x.transpose() << ") must be finite with z > 0";
        throw std::invalid_argument(os.str());
      }
    }
    if (k == 0) continue;
    if (!(f.t_ns > frames[k - 1].t_ns)) {
      std::ostringstream os;
      os << "VisualInertialInitializer::Initialize: frames[" << k << "].t_ns (" << f.t_ns
         << ") is not greater than frames[" << k - 1 << "].t_ns (" << frames[k - 1].t_ns << ")";
      throw std::invalid_argument(os.str());
    }
    if (!f.imu_from_prev) {
      throw std::invalid_argument("VisualInertialInitializer::Initialize: frames[" +
                                  std::to_string(k) + "].imu_from_prev is null (only frames[0] may "
                                  "lack a preintegration)");
    }
    const double dt_frames = 1e-9 * static_cast<double>(f.t_ns - frames[k - 1].t_ns);
    // A preintegration over a different interval would silently corrupt the alignment.
    if (std::abs(f.imu_from_prev->sum_dt() - dt_frames) > 1e-3) {
      std::ostringstream os;
      os << "VisualInertialInitializer::Initialize: frames[" << k << "].imu_from_prev covers "
         << f.imu_from_prev->sum_dt() << " s but the frames are " << dt_frames << " s apart";
      throw std::invalid_argument(os.str());
    }
  }
}

// Yaw of a rotation matrix (z-y-x Euler convention).
double Yaw(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Moves the world so that body 0 is at the origin with zero yaw (the gauge of
// the output; yaw and position are unobservable for VIO).
void ApplyGauge(std::vector<ImuState>* states, std::map<int64_t, Eigen::Vector3d>* points_w) {
  const Eigen::Matrix3d R_fix =
      Eigen::AngleAxisd(-Yaw(states->front().q_w_b.toRotationMatrix()), Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  const Eigen::Vector3d p0 = states->front().p_w_b;
  for (ImuState& st : *states) {
    st.p_w_b = R_fix * (st.p_w_b - p0);
    st.q_w_b = Eigen::Quaterniond(R_fix * st.q_w_b.toRotationMatrix()).normalized();
    st.v_w = R_fix * st.v_w;
  }
  for (auto& [id, p] : *points_w) p = R_fix * (p - p0);
}

// Joint visual-inertial bundle adjustment started from the aligned solution:
// ImuFactor between consecutive frames, ReprojectionFactor (inverse depth in
// the first observing camera, Huber loss), extrinsic fixed, ba held at zero.
// The four gauge directions (position, yaw) are left free; LM damping keeps
// them put and ApplyGauge fixes them afterwards. Returns false (leaving the
// inputs unchanged) if Ceres does not produce a usable solution.
bool RefineVisualInertial(const std::vector<FeatureObservations>& obs,
                          const std::vector<std::shared_ptr<ImuPreintegration>>& pre,
                          const Eigen::Isometry3d& T_b_c, const InitializerOptions& options,
                          std::vector<ImuState>* states,
                          std::map<int64_t, Eigen::Vector3d>* points_w, std::string* report) {
  const int N = static_cast<int>(states->size());
  std::vector<std::array<double, 7>> pose(N);
  std::vector<std::array<double, 9>> speed_bias(N);
  for (int k = 0; k < N; ++k) {
    const ImuState& st = (*states)[k];
    pose[k] = {st.p_w_b.x(), st.p_w_b.y(), st.p_w_b.z(), st.q_w_b.x(), st.q_w_b.y(),
               st.q_w_b.z(), st.q_w_b.w()};
    speed_bias[k] = {st.v_w.x(), st.v_w.y(), st.v_w.z(), st.ba.x(), st.ba.y(), st.ba.z(),
                     st.bg.x(), st.bg.y(), st.bg.z()};
  }
  const Eigen::Quaterniond q_b_c(T_b_c.linear());
  std::array<double, 7> extrinsic = {T_b_c.translation().x(), T_b_c.translation().y(),
                                     T_b_c.translation().z(), q_b_c.x(), q_b_c.y(), q_b_c.z(),
                                     q_b_c.w()};

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  PoseManifold pose_manifold;
  ceres::SubsetManifold hold_ba(9, {3, 4, 5});
  for (int k = 1; k < N; ++k) {
    problem.AddResidualBlock(ImuFactor::Create(pre[k]), nullptr, pose[k - 1].data(),
                             speed_bias[k - 1].data(), pose[k].data(), speed_bias[k].data());
  }
  ReprojectionParams reprojection;
  reprojection.focal_length_px = options.focal_length_px;
  reprojection.pixel_sigma_px = options.pixel_sigma_px;
  struct Anchored {
    int anchor;
    double inv_depth;
  };
  std::map<int64_t, Anchored> features;
  const Eigen::Isometry3d T_c_b = T_b_c.inverse();
  for (const auto& [id, p_w] : *points_w) {
    int anchor = 0;
    while (anchor < N && obs[anchor].count(id) == 0) ++anchor;
    if (anchor >= N) continue;
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    T_w_b.linear() = (*states)[anchor].q_w_b.toRotationMatrix();
    T_w_b.translation() = (*states)[anchor].p_w_b;
    const double z = (T_c_b * T_w_b.inverse() * p_w).z();
    // A residual that cannot be evaluated at the start makes Ceres abandon the whole solve:
    // keep only points in front of every camera that sees them.
    // (The factor's point is the anchor ray at depth z.)
    bool in_front = z > reprojection.min_depth_m;
    const Eigen::Vector3d& x_a = obs[anchor].at(id);
    const Eigen::Vector3d p_ray_w = T_w_b * T_b_c * (x_a / x_a.z() * z);
    for (int k = anchor + 1; k < N && in_front; ++k) {
      if (obs[k].count(id) == 0) continue;
      Eigen::Isometry3d T_w_bk = Eigen::Isometry3d::Identity();
      T_w_bk.linear() = (*states)[k].q_w_b.toRotationMatrix();
      T_w_bk.translation() = (*states)[k].p_w_b;
      in_front = (T_c_b * T_w_bk.inverse() * p_ray_w).z() > reprojection.min_depth_m;
    }
    if (!in_front) continue;
    features[id] = Anchored{anchor, 1.0 / z};
  }
  for (auto& [id, f] : features) {
    const Eigen::Vector3d& x_i = obs[f.anchor].at(id);
    for (int k = f.anchor + 1; k < N; ++k) {
      const auto it = obs[k].find(id);
      if (it == obs[k].end()) continue;
      problem.AddResidualBlock(
          ReprojectionFactor::Create(x_i.head<2>() / x_i.z(),
                                     it->second.head<2>() / it->second.z(), reprojection),
          new ceres::HuberLoss(options.ba_huber_px / options.pixel_sigma_px),
          pose[f.anchor].data(), pose[k].data(), extrinsic.data(), &f.inv_depth);
    }
  }
  for (int k = 0; k < N; ++k) {
    problem.SetManifold(pose[k].data(), &pose_manifold);
    problem.SetManifold(speed_bias[k].data(), &hold_ba);
  }
  if (problem.HasParameterBlock(extrinsic.data())) {
    problem.SetManifold(extrinsic.data(), &pose_manifold);
    problem.SetParameterBlockConstant(extrinsic.data());
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options.refine_max_iterations;
  solver_options.num_threads = 1;
  // Rejected steps (a point briefly behind a camera) are normal here; keep stderr for errors.
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  *report = summary.BriefReport();
  if (!summary.IsSolutionUsable() || summary.final_cost > summary.initial_cost) return false;

  for (int k = 0; k < N; ++k) {
    ImuState& st = (*states)[k];
    st.p_w_b = Eigen::Vector3d(pose[k][0], pose[k][1], pose[k][2]);
    st.q_w_b = Eigen::Quaterniond(pose[k][6], pose[k][3], pose[k][4], pose[k][5]).normalized();
    st.v_w = Eigen::Vector3d(speed_bias[k][0], speed_bias[k][1], speed_bias[k][2]);
    st.bg = Eigen::Vector3d(speed_bias[k][6], speed_bias[k][7], speed_bias[k][8]);
  }
  points_w->clear();
  for (const auto& [id, f] : features) {
    if (!(f.inv_depth > 0.0)) continue;
    const Eigen::Vector3d& x = obs[f.anchor].at(id);
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    T_w_b.linear() = (*states)[f.anchor].q_w_b.toRotationMatrix();
    T_w_b.translation() = (*states)[f.anchor].p_w_b;
    (*points_w)[id] = T_w_b * T_b_c * (x / x.z() / f.inv_depth);
  }
  // Keep the preintegrations consistent with the refined gyro biases.
  for (int k = 1; k < N; ++k) pre[k]->Repropagate(Eigen::Vector3d::Zero(), (*states)[k - 1].bg);
  return true;
}

}  // namespace

VisualInertialInitializer::VisualInertialInitializer(const InitializerOptions& options)
    : options_(options) {
  options_.Validate();
}

InitResult VisualInertialInitializer::Initialize(const std::vector<InitFrame>& frames,
                                                 const Eigen::Isometry3d& T_b_c) const {
  ValidateInput(frames, T_b_c);
  InitResult result;
  const int N = static_cast<int>(frames.size());
  if (N < options_.min_frames) {
    result.failure_reason = "initialization: " + std::to_string(N) +
                            " frames, need min_frames = " + std::to_string(options_.min_frames);
    return result;
  }
  std::vector<FeatureObservations> obs(N);
  std::vector<std::shared_ptr<ImuPreintegration>> pre(N);
  for (int k = 0; k < N; ++k) {
    obs[k] = frames[k].features;
    pre[k] = frames[k].imu_from_prev;
  }
  const int last = N - 1;

  // Candidate reference frames, oldest first (the longest baseline), as VINS-Mono.
  std::vector<int> candidates;
  double best_parallax = 0.0;
  int best_common = 0;
  for (int l = 0; l < last; ++l) {
    int common = 0;
    const double parallax = AverageParallaxPx(obs[l], obs[last], options_.focal_length_px, &common);
    if (common >= options_.min_common_features && parallax > best_parallax) {
      best_parallax = parallax;
    }
    best_common = std::max(best_common, common);
    if (common >= options_.min_common_features && parallax > options_.min_parallax_px) {
      candidates.push_back(l);
    }
  }
  if (candidates.empty()) {
    std::ostringstream os;
    os << "initialization: no frame pairs with the newest frame with >= min_common_features = "
       << options_.min_common_features << " features (best " << best_common
       << ") and average parallax > min_parallax_px = " << options_.min_parallax_px
       << " px (best " << best_parallax << " px)";
    result.failure_reason = os.str();
    return result;
  }

  const InitialSfm sfm(options_);
  std::string reasons;
  for (const int l : candidates) {
    auto fail = [&](const std::string& why) {
      reasons += (reasons.empty() ? "" : "; ") + std::string("l=") + std::to_string(l) + ": " + why;
    };
    const RelativePoseResult rel = EstimateRelativePose(obs[l], obs[last], options_);
    if (!rel.success) {
      fail(rel.failure_reason);
      continue;
    }
    const SfmResult sfm_result = sfm.Solve(obs, l, rel.T_i_j);
    if (!sfm_result.success) {
      fail(sfm_result.failure_reason);
      continue;
    }
    const AlignmentResult align = AlignVisualInertial(sfm_result.T_l_c, T_b_c, pre, options_);
    if (!align.success) {
      fail(align.failure_reason);
      continue;
    }

    // Rotate c0 so that gravity is -z; the yaw and origin gauge is fixed below.
    const Eigen::Matrix3d R_w_c0 =
        Eigen::Quaterniond::FromTwoVectors(align.gravity_c0.normalized(), -Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    const double s = align.scale;
    std::vector<ImuState> states(N);
    for (int k = 0; k < N; ++k) {
      const Eigen::Matrix3d R_c0_b = sfm_result.T_l_c[k].linear() * T_b_c.linear().transpose();
      ImuState& st = states[k];
      st.p_w_b = R_w_c0 * (s * sfm_result.T_l_c[k].translation() - R_c0_b * T_b_c.translation());
      st.q_w_b = Eigen::Quaterniond(R_w_c0 * R_c0_b).normalized();
      st.v_w = R_w_c0 * align.v_c0_b[k];
      st.ba.setZero();
      st.bg = align.bg;
    }
    std::map<int64_t, Eigen::Vector3d> points_w;
    for (const auto& [id, X_l] : sfm_result.points_l) points_w[id] = R_w_c0 * (s * X_l);
    result.scale_linear = s;
    result.gravity_in_c0_linear = align.gravity_c0;
    result.refined = false;
    if (options_.refine_visual_inertial) {
      result.refined = RefineVisualInertial(obs, pre, T_b_c, options_, &states, &points_w,
                                            &result.refinement_report);
    }
    ApplyGauge(&states, &points_w);

    // Reference-frame quantities from the (refined) states: camera l is c0 and
    // the SfM unit is the camera baseline l -> newest.
    auto camera_pose = [&](int k) {
      Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
      T_w_b.linear() = states[k].q_w_b.toRotationMatrix();
      T_w_b.translation() = states[k].p_w_b;
      return Eigen::Isometry3d(T_w_b * T_b_c);
    };
    const Eigen::Isometry3d T_w_cl = camera_pose(l);
    result.scale = (camera_pose(last).translation() - T_w_cl.translation()).norm();
    result.gravity_in_c0 = T_w_cl.linear().transpose() *
                           Eigen::Vector3d(0, 0, -options_.gravity_magnitude);
    result.R_w_c0 = T_w_cl.linear();
    for (const auto& [id, p_w] : points_w) {
      for (int k = 0; k < N; ++k) {
        if (obs[k].count(id) == 0) continue;
        result.depth_in_first_camera_m[id] = (camera_pose(k).inverse() * p_w).z();
        break;
      }
    }
    result.states = std::move(states);
    result.points_w = std::move(points_w);
    result.reference_frame = l;
    result.sfm_rms_px = sfm_result.ba_rms_px;
    result.alignment_rms = align.residual_rms;
    result.success = true;
    return result;
  }
  result.failure_reason = "initialization failed for every candidate pair: " + reasons;
  return result;
}

}  // namespace mdevio::backend
