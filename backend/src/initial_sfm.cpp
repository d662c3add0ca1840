#include "mdevio/backend/initial_sfm.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <ceres/ceres.h>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "mdevio/factors/pose_manifold.h"

namespace mdevio::backend {
namespace {

// Reprojection of a point given in the reference frame l into a camera whose
// pose T_l_c is stored VINS-style as [p q] (PoseManifold layout).
struct SfmReprojectionError {
  SfmReprojectionError(const Eigen::Vector2d& observed, double weight)
      : observed_(observed), weight_(weight) {}

  template <typename T>
  bool operator()(const T* const pose_l_c, const T* const point_l, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p_l_c(pose_l_c[0], pose_l_c[1], pose_l_c[2]);
    const Eigen::Quaternion<T> q_l_c(pose_l_c[6], pose_l_c[3], pose_l_c[4], pose_l_c[5]);
    const Eigen::Matrix<T, 3, 1> X_l(point_l[0], point_l[1], point_l[2]);
    const Eigen::Matrix<T, 3, 1> X_c = q_l_c.normalized().conjugate() * (X_l - p_l_c);
    // A point behind the camera makes the step invalid rather than wrapping around.
    if (!(X_c.z() > T(1e-6))) return false;
    residual[0] = T(weight_) * (X_c.x() / X_c.z() - T(observed_.x()));
    residual[1] = T(weight_) * (X_c.y() / X_c.z() - T(observed_.y()));
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, double weight) {
    return new ceres::AutoDiffCostFunction<SfmReprojectionError, 2, 7, 3>(
        new SfmReprojectionError(observed, weight));
  }

 private:
  Eigen::Vector2d observed_;
  double weight_;
};

using Track = std::vector<std::pair<int, Eigen::Vector3d>>;  // (frame, normalized obs)

std::map<int64_t, Track> BuildTracks(const std::vector<FeatureObservations>& frames) {
  std::map<int64_t, Track> tracks;
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) {
    for (const auto& [id, x] : frames[i]) tracks[id].emplace_back(i, x);
  }
  return tracks;
}

// Pixel error of a world point seen at x (normalized) by camera T_c_w; negative
// depth returns infinity.
double ReprojectionErrorPx(const Eigen::Isometry3d& T_c_w, const Eigen::Vector3d& p_w,
                           const Eigen::Vector3d& x, double focal, double* depth) {
  const Eigen::Vector3d p_c = T_c_w * p_w;
  *depth = p_c.z();
  if (!(p_c.z() > 0.0)) return std::numeric_limits<double>::infinity();
  return focal * (p_c.head<2>() / p_c.z() - x.head<2>() / x.z()).norm();
}

}  // namespace

double AverageParallaxPx(const FeatureObservations& a, const FeatureObservations& b,
                         double focal_length_px, int* num_common) {
  double sum = 0.0;
  int n = 0;
  for (const auto& [id, xa] : a) {
    const auto it = b.find(id);
    if (it == b.end()) continue;
    sum += (xa.head<2>() / xa.z() - it->second.head<2>() / it->second.z()).norm();
    ++n;
  }
  if (num_common != nullptr) *num_common = n;
  return n > 0 ? focal_length_px * sum / n : 0.0;
}

RelativePoseResult EstimateRelativePose(const FeatureObservations& frame_i,
                                        const FeatureObservations& frame_j,
                                        const InitializerOptions& options) {
  RelativePoseResult result;
  std::vector<cv::Point2d> pts_i, pts_j;
  for (const auto& [id, xi] : frame_i) {
    const auto it = frame_j.find(id);
    if (it == frame_j.end()) continue;
    pts_i.emplace_back(xi.x() / xi.z(), xi.y() / xi.z());
    pts_j.emplace_back(it->second.x() / it->second.z(), it->second.y() / it->second.z());
  }
  if (static_cast<int>(pts_i.size()) < options.min_common_features) {
    result.failure_reason = "relative pose: " + std::to_string(pts_i.size()) +
                            " common features, need min_common_features = " +
                            std::to_string(options.min_common_features);
    return result;
  }
  // Identity intrinsics: the points are already normalized.
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat mask;
  const cv::Mat E = cv::findEssentialMat(pts_i, pts_j, K, cv::RANSAC, options.ransac_confidence,
                                         options.ransac_threshold_px / options.focal_length_px,
                                         mask);
  if (E.rows != 3 || E.cols != 3) {
    result.failure_reason = "relative pose: five-point RANSAC found no essential matrix";
    return result;
  }
  cv::Mat R_cv, t_cv;
  // recoverPose: x_j = R x_i + t (points from camera i to camera j).
  result.num_inliers = cv::recoverPose(E, pts_i, pts_j, K, R_cv, t_cv, mask);
  if (result.num_inliers < options.min_relative_pose_inliers) {
    result.failure_reason = "relative pose: " + std::to_string(result.num_inliers) +
                            " cheirality inliers, need min_relative_pose_inliers = " +
                            std::to_string(options.min_relative_pose_inliers);
    return result;
  }
  Eigen::Matrix3d R_j_i;
  Eigen::Vector3d t_j_i;
  cv::cv2eigen(R_cv, R_j_i);
  cv::cv2eigen(t_cv, t_j_i);

  // Parallax that the rotation alone does not explain; pure rotation leaves noise.
  double sum = 0.0;
  int n = 0;
  for (size_t k = 0; k < pts_i.size(); ++k) {
    if (mask.at<uchar>(static_cast<int>(k)) == 0) continue;
    const Eigen::Vector3d xi(pts_i[k].x, pts_i[k].y, 1.0);
    const Eigen::Vector3d r = R_j_i * xi;
    if (!(r.z() > 0.0)) continue;
    sum += (r.head<2>() / r.z() - Eigen::Vector2d(pts_j[k].x, pts_j[k].y)).norm();
    ++n;
  }
  result.rotation_compensated_parallax_px = n > 0 ? options.focal_length_px * sum / n : 0.0;
  if (result.rotation_compensated_parallax_px < options.min_rotation_compensated_parallax_px) {
    std::ostringstream os;
    os << "relative pose: rotation-compensated parallax " << result.rotation_compensated_parallax_px
       << " px < min_rotation_compensated_parallax_px = "
       << options.min_rotation_compensated_parallax_px << " (pure rotation or no translation)";
    result.failure_reason = os.str();
    return result;
  }
  Eigen::Isometry3d T_j_i = Eigen::Isometry3d::Identity();
  T_j_i.linear() = R_j_i;
  T_j_i.translation() = t_j_i.normalized();
  result.T_i_j = T_j_i.inverse();
  result.success = true;
  return result;
}

bool TriangulateDlt(const std::vector<Eigen::Isometry3d>& T_c_w,
                    const std::vector<Eigen::Vector3d>& observations, Eigen::Vector3d* p_w) {
  if (T_c_w.size() != observations.size() || T_c_w.size() < 2) return false;
  Eigen::MatrixXd A(2 * T_c_w.size(), 4);
  for (size_t k = 0; k < T_c_w.size(); ++k) {
    const Eigen::Matrix<double, 3, 4> P = T_c_w[k].matrix().topRows<3>();
    const double x = observations[k].x() / observations[k].z();
    const double y = observations[k].y() / observations[k].z();
    A.row(2 * k) = x * P.row(2) - P.row(0);
    A.row(2 * k + 1) = y * P.row(2) - P.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (!(std::abs(X(3)) > 1e-12)) return false;
  *p_w = X.head<3>() / X(3);
  return p_w->allFinite();
}

InitialSfm::InitialSfm(const InitializerOptions& options) : options_(options) {
  options_.Validate();
}

SfmResult InitialSfm::Solve(const std::vector<FeatureObservations>& frames, int reference_frame,
                            const Eigen::Isometry3d& T_l_newest) const {
  const int N = static_cast<int>(frames.size());
  if (N < 2) {
    throw std::invalid_argument("InitialSfm::Solve: need at least 2 frames, got " +
                                std::to_string(N));
  }
  if (reference_frame < 0 || reference_frame >= N - 1) {
    throw std::invalid_argument("InitialSfm::Solve: reference_frame " +
                                std::to_string(reference_frame) + " outside [0, " +
                                std::to_string(N - 2) + "]");
  }
  const int l = reference_frame, last = N - 1;
  const double focal = options_.focal_length_px;
  SfmResult result;
  result.reference_frame = l;

  std::vector<Eigen::Isometry3d> T_c_l(N, Eigen::Isometry3d::Identity());  // reference -> camera
  std::vector<bool> posed(N, false);
  T_c_l[last] = T_l_newest.inverse();
  posed[l] = posed[last] = true;

  const std::map<int64_t, Track> tracks = BuildTracks(frames);
  std::map<int64_t, Eigen::Vector3d> points;  // in the reference frame

  // Triangulates every feature with >= 2 observations in posed frames that has no point yet.
  auto triangulate_new = [&]() {
    for (const auto& [id, track] : tracks) {
      if (points.count(id) != 0) continue;
      std::vector<Eigen::Isometry3d> poses;
      std::vector<Eigen::Vector3d> obs;
      for (const auto& [f, x] : track) {
        if (!posed[f]) continue;
        poses.push_back(T_c_l[f]);
        obs.push_back(x);
      }
      Eigen::Vector3d p;
      if (!TriangulateDlt(poses, obs, &p)) continue;
      bool ok = true;
      for (size_t k = 0; k < poses.size() && ok; ++k) {
        double depth = 0.0;
        const double err = ReprojectionErrorPx(poses[k], p, obs[k], focal, &depth);
        ok = depth > options_.min_triangulation_depth && err <= options_.max_triangulation_error_px;
      }
      if (ok) points[id] = p;
    }
  };
  triangulate_new();

  // PnP for the remaining frames, starting from a posed neighbour.
  std::vector<std::pair<int, int>> order;  // (frame, neighbour used as initial guess)
  for (int i = l + 1; i < last; ++i) order.emplace_back(i, i - 1);
  for (int i = l - 1; i >= 0; --i) order.emplace_back(i, i + 1);
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  for (const auto& [i, neighbour] : order) {
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (const auto& [id, x] : frames[i]) {
      const auto it = points.find(id);
      if (it == points.end()) continue;
      obj.emplace_back(it->second.x(), it->second.y(), it->second.z());
      img.emplace_back(x.x() / x.z(), x.y() / x.z());
    }
    if (static_cast<int>(obj.size()) < options_.min_pnp_points) {
      result.failure_reason = "SfM: frame " + std::to_string(i) + " sees " +
                              std::to_string(obj.size()) +
                              " triangulated features, need min_pnp_points = " +
                              std::to_string(options_.min_pnp_points);
      return result;
    }
    cv::Mat R_guess, rvec, tvec;
    cv::eigen2cv(Eigen::Matrix3d(T_c_l[neighbour].linear()), R_guess);
    cv::Rodrigues(R_guess, rvec);
    cv::eigen2cv(Eigen::Vector3d(T_c_l[neighbour].translation()), tvec);
    std::vector<int> inliers;
    const bool ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, true, 100,
                                       static_cast<float>(3.0 * options_.ransac_threshold_px /
                                                          focal),
                                       options_.ransac_confidence, inliers, cv::SOLVEPNP_ITERATIVE);
    if (!ok || static_cast<int>(inliers.size()) < options_.min_pnp_points) {
      result.failure_reason = "SfM: PnP failed for frame " + std::to_string(i) + " (" +
                              std::to_string(inliers.size()) + " inliers of " +
                              std::to_string(obj.size()) + ")";
      return result;
    }
    cv::Mat R_cv;
    cv::Rodrigues(rvec, R_cv);
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    cv::cv2eigen(R_cv, R);
    cv::cv2eigen(tvec, t);
    T_c_l[i].linear() = R;
    T_c_l[i].translation() = t;
    posed[i] = true;
    triangulate_new();
  }

  // Full bundle adjustment over all poses and points; frame l fixes the gauge
  // (the scale gauge stays free and is reset afterwards).
  std::vector<std::array<double, 7>> pose(N);
  for (int i = 0; i < N; ++i) {
    const Eigen::Isometry3d T_l_c = T_c_l[i].inverse();
    const Eigen::Quaterniond q(T_l_c.linear());
    pose[i] = {T_l_c.translation().x(), T_l_c.translation().y(), T_l_c.translation().z(),
               q.x(), q.y(), q.z(), q.w()};
  }
  std::map<int64_t, std::array<double, 3>> point_blocks;
  for (const auto& [id, p] : points) point_blocks[id] = {p.x(), p.y(), p.z()};

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  PoseManifold pose_manifold;
  const double weight = focal / options_.pixel_sigma_px;
  for (auto& [id, block] : point_blocks) {
    for (const auto& [f, x] : tracks.at(id)) {
      problem.AddResidualBlock(
          SfmReprojectionError::Create(x.head<2>() / x.z(), weight),
          new ceres::HuberLoss(options_.ba_huber_px / options_.pixel_sigma_px), pose[f].data(),
          block.data());
    }
  }
  for (int i = 0; i < N; ++i) {
    if (!problem.HasParameterBlock(pose[i].data())) {
      result.failure_reason = "SfM: frame " + std::to_string(i) + " observes no triangulated point";
      return result;
    }
    problem.SetManifold(pose[i].data(), &pose_manifold);
  }
  problem.SetParameterBlockConstant(pose[l].data());
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options_.ba_max_iterations;
  solver_options.num_threads = 1;
  // Rejected steps (a point briefly behind a camera) are normal here; keep stderr for errors.
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.ba_iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    result.failure_reason = "SfM: bundle adjustment failed: " + summary.message;
    return result;
  }

  // Scale gauge: baseline l -> newest back to 1.
  const double baseline =
      (Eigen::Vector3d(pose[last][0], pose[last][1], pose[last][2]) -
       Eigen::Vector3d(pose[l][0], pose[l][1], pose[l][2]))
          .norm();
  if (!(baseline > 1e-9) || !std::isfinite(baseline)) {
    result.failure_reason = "SfM: bundle adjustment collapsed the baseline";
    return result;
  }
  result.T_l_c.resize(N);
  for (int i = 0; i < N; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(pose[i][6], pose[i][3], pose[i][4], pose[i][5])
                     .normalized()
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(pose[i][0], pose[i][1], pose[i][2]) / baseline;
    result.T_l_c[i] = T;
  }
  // Points the robust loss gave up on (an observation still off by more than
  // max_triangulation_error_px) are dropped rather than handed to the estimator;
  // the RMS is taken over the points kept.
  double sum_sq = 0.0;
  int kept_obs = 0;
  for (const auto& [id, block] : point_blocks) {
    const Eigen::Vector3d p = Eigen::Vector3d(block[0], block[1], block[2]) / baseline;
    double point_sq = 0.0, worst = 0.0;
    const Track& track = tracks.at(id);
    for (const auto& [f, x] : track) {
      double depth = 0.0;
      const double e = ReprojectionErrorPx(result.T_l_c[f].inverse(), p, x, focal, &depth);
      if (!(depth > 0.0)) worst = std::numeric_limits<double>::infinity();
      worst = std::max(worst, e);
      point_sq += e * e;
    }
    if (!(worst <= options_.max_triangulation_error_px)) {
      ++result.num_rejected_points;
      continue;
    }
    result.points_l[id] = p;
    sum_sq += point_sq;
    kept_obs += static_cast<int>(track.size());
  }
  result.ba_rms_px = kept_obs > 0 ? std::sqrt(sum_sq / kept_obs) : 0.0;
  if (static_cast<int>(result.points_l.size()) < options_.min_common_features) {
    result.failure_reason = "SfM: " + std::to_string(result.points_l.size()) +
                            " points left after bundle adjustment (" +
                            std::to_string(result.num_rejected_points) +
                            " rejected), need min_common_features = " +
                            std::to_string(options_.min_common_features);
    return result;
  }
  if (!(result.ba_rms_px <= options_.max_ba_rms_px)) {
    std::ostringstream os;
    os << "SfM: bundle adjustment RMS " << result.ba_rms_px
       << " px > max_ba_rms_px = " << options_.max_ba_rms_px;
    result.failure_reason = os.str();
    return result;
  }
  result.success = true;
  return result;
}

}  // namespace mdevio::backend
