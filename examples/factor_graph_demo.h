// A small visual-inertial problem built with factors/ only: the drop-in use of the
// factor library, shared by the example program and its test.
//
// Ground truth: a smooth analytic body trajectory with exact IMU (200 Hz), keyframes
// at 10 Hz, landmarks in front of the camera anchored in the first keyframe that sees
// them, a simulated depth network (unknown affine s, t plus noise) and ordinal pairs
// drawn from it. The estimate starts perturbed and is solved with Ceres, with poses on
// mdevio::PoseManifold, exactly as a VINS-Mono-style estimator would add the factors.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include "mdevio/factors/depth_prior_factor.h"
#include "mdevio/factors/imu_factor.h"
#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/factors/ordinal_hinge_factor.h"
#include "mdevio/factors/pose_manifold.h"
#include "mdevio/factors/reprojection_factor.h"
#include "mdevio/factors/so3.h"

namespace mdevio::demo {

struct DemoOptions {
  int num_keyframes = 11;          // at 10 Hz: 1 s of motion
  int num_landmarks = 60;
  double pixel_sigma_px = 0.5;     // observation noise actually added
  double depth_noise_rel = 0.03;   // simulated network: relative noise on inverse depth
  double w_D = 300.0;              // depth weight (paper, TartanGround)
  double w_O = 10.0;               // ordinal weight (paper)
  bool use_depth_priors = true;
  bool use_ordinal = true;
  double position_perturbation_m = 0.10;
  double rotation_perturbation_rad = 0.035;
  double inverse_depth_perturbation_rel = 0.3;
  double accel_bias_prior_sigma = 0.02;  // m/s^2
  double gyro_bias_prior_sigma = 0.002;  // rad/s
  unsigned seed = 7;
  bool verbose = false;
};

struct DemoResult {
  int num_imu_factors = 0, num_reprojection = 0, num_depth_priors = 0, num_ordinal = 0;
  double position_rmse_initial_m = 0, position_rmse_final_m = 0;
  double rotation_max_final_deg = 0;
  double velocity_rmse_final = 0;
  double inverse_depth_rel_rmse_initial = 0, inverse_depth_rel_rmse_final = 0;
  double s_est = 0, t_est = 0, s_true = 0, t_true = 0;
  bool converged = false;
  std::string solver_report;
};

// Analytic trajectory: p(t), and R(t) = Exp(phi(t)) so that the body rate is Jr(phi) phi'.
struct AnalyticTrajectory {
  Eigen::Vector3d Position(double t) const {
    return {1.5 * t + 0.3 * std::sin(2.0 * t), 0.5 * std::sin(1.5 * t), 0.2 * std::cos(1.1 * t)};
  }
  Eigen::Vector3d Velocity(double t) const {
    return {1.5 + 0.6 * std::cos(2.0 * t), 0.75 * std::cos(1.5 * t), -0.22 * std::sin(1.1 * t)};
  }
  Eigen::Vector3d Acceleration(double t) const {
    return {-1.2 * std::sin(2.0 * t), -1.125 * std::sin(1.5 * t), -0.242 * std::cos(1.1 * t)};
  }
  Eigen::Vector3d Phi(double t) const {
    return {0.15 * std::sin(1.3 * t), 0.2 * std::sin(0.9 * t), 0.3 * std::sin(0.8 * t)};
  }
  Eigen::Vector3d PhiDot(double t) const {
    return {0.195 * std::cos(1.3 * t), 0.18 * std::cos(0.9 * t), 0.24 * std::cos(0.8 * t)};
  }
  Eigen::Quaterniond Orientation(double t) const { return ExpQ(Phi(t)); }
  Eigen::Vector3d BodyRate(double t) const { return RightJacobian(Phi(t)) * PhiDot(t); }
};

inline DemoResult RunFactorGraphDemo(const DemoOptions& opt) {
  std::mt19937 rng(opt.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const AnalyticTrajectory traj;
  const Eigen::Vector3d gravity(0, 0, -9.81);

  // Camera looks along body x (camera z = body x, camera x = -body y, camera y = -body z).
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Quaterniond q_b_c(R_b_c);
  const Eigen::Vector3d p_b_c(0.05, 0.02, -0.01);
  double extrinsic[7] = {p_b_c.x(), p_b_c.y(), p_b_c.z(), q_b_c.x(), q_b_c.y(), q_b_c.z(),
                         q_b_c.w()};
  const double focal = 460.0;

  // IMU at 200 Hz, noise-free, zero bias.
  const int64_t dt_imu_ns = 5'000'000, dt_kf_ns = 100'000'000;
  std::vector<ImuSample> imu;
  for (int64_t t = 0; t <= dt_kf_ns * (opt.num_keyframes - 1); t += dt_imu_ns) {
    const double ts = 1e-9 * static_cast<double>(t);
    ImuSample s;
    s.t_ns = t;
    s.acc = traj.Orientation(ts).conjugate() * (traj.Acceleration(ts) - gravity);
    s.gyr = traj.BodyRate(ts);
    imu.push_back(s);
  }

  const int K = opt.num_keyframes;
  std::vector<std::array<double, 7>> pose_true(K), pose(K);
  std::vector<std::array<double, 9>> sb_true(K), sb(K);
  for (int k = 0; k < K; ++k) {
    const double t = 0.1 * k;
    const Eigen::Vector3d p = traj.Position(t), v = traj.Velocity(t);
    const Eigen::Quaterniond q = traj.Orientation(t);
    pose_true[k] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    sb_true[k] = {v.x(), v.y(), v.z(), 0, 0, 0, 0, 0, 0};
  }

  // Landmarks 3-12 m in front of the first camera, spread over the field of view.
  struct Landmark {
    Eigen::Vector3d p_w;
    int anchor = -1;
    Eigen::Vector2d uv_anchor;
    double lambda_true = 0;
  };
  const Eigen::Quaterniond q0 = traj.Orientation(0.0);
  const Eigen::Vector3d p0 = traj.Position(0.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), depth(3.0, 12.0);
  std::vector<Landmark> landmarks(opt.num_landmarks);
  for (auto& l : landmarks) {
    const double z = depth(rng);
    const Eigen::Vector3d p_c(0.6 * uni(rng) * z, 0.4 * uni(rng) * z, z);
    l.p_w = q0 * (q_b_c * p_c + p_b_c) + p0;
  }

  auto project = [&](const std::array<double, 7>& T_w_b, const Eigen::Vector3d& p_w,
                     Eigen::Vector2d* uv, double* z) {
    const Eigen::Vector3d p_wb(T_w_b[0], T_w_b[1], T_w_b[2]);
    const Eigen::Quaterniond q_wb(T_w_b[6], T_w_b[3], T_w_b[4], T_w_b[5]);
    const Eigen::Vector3d p_c = q_b_c.conjugate() * (q_wb.conjugate() * (p_w - p_wb) - p_b_c);
    *z = p_c.z();
    *uv = p_c.head<2>() / p_c.z();
    return p_c.z() > 0.5 && std::abs(uv->x()) < 0.8 && std::abs(uv->y()) < 0.55;
  };

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  PoseManifold pose_manifold;
  DemoResult result;

  // Perturbed start (keyframe 0 is the gauge: fixed at ground truth).
  for (int k = 0; k < K; ++k) {
    pose[k] = pose_true[k];
    sb[k] = sb_true[k];
    if (k == 0) continue;
    for (int a = 0; a < 3; ++a) pose[k][a] += opt.position_perturbation_m * gauss(rng);
    const Eigen::Quaterniond q(pose[k][6], pose[k][3], pose[k][4], pose[k][5]);
    const Eigen::Quaterniond qp =
        q * ExpQ(Eigen::Vector3d(opt.rotation_perturbation_rad *
                                 Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng))));
    pose[k][3] = qp.x(), pose[k][4] = qp.y(), pose[k][5] = qp.z(), pose[k][6] = qp.w();
    for (int a = 0; a < 3; ++a) sb[k][a] += 0.1 * gauss(rng);
  }
  for (int k = 0; k < K; ++k) {
    problem.AddParameterBlock(pose[k].data(), 7, &pose_manifold);
    problem.AddParameterBlock(sb[k].data(), 9);
  }
  problem.SetParameterBlockConstant(pose[0].data());
  // Bias prior on the first keyframe, as an initializer would leave it: over a 1 s window the
  // biases are otherwise only weakly observable and absorb the pixel noise.
  {
    Eigen::VectorXd mean = Eigen::Map<const Eigen::VectorXd>(sb[0].data(), 9);
    mean.head<3>().setZero();  // velocity stays free: the prior's rows for it are zero
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(9, 9);
    A.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity() / opt.accel_bias_prior_sigma;
    A.block<3, 3>(6, 6) = Eigen::Matrix3d::Identity() / opt.gyro_bias_prior_sigma;
    problem.AddResidualBlock(new ceres::NormalPrior(A, mean), nullptr, sb[0].data());
  }
  problem.AddParameterBlock(extrinsic, 7, &pose_manifold);
  problem.SetParameterBlockConstant(extrinsic);

  // IMU factors between consecutive keyframes.
  std::vector<std::shared_ptr<const ImuPreintegration>> preints;
  for (int k = 0; k + 1 < K; ++k) {
    auto pre = std::make_shared<ImuPreintegration>(
        IntegrateImuInterval(imu, k * dt_kf_ns, (k + 1) * dt_kf_ns, ImuNoiseParams{},
                             Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    problem.AddResidualBlock(ImuFactor::Create(pre), nullptr, pose[k].data(), sb[k].data(),
                             pose[k + 1].data(), sb[k + 1].data());
    preints.push_back(pre);
    ++result.num_imu_factors;
  }

  // Reprojection factors, Huber-robustified as in VINS-Mono.
  ReprojectionParams rp;
  rp.focal_length_px = focal;
  rp.pixel_sigma_px = 1.5;
  std::vector<double> inv_depth(landmarks.size());
  ceres::LossFunction* huber = new ceres::HuberLoss(1.0);  // owned by the problem
  const double px_noise = opt.pixel_sigma_px / focal;
  for (size_t i = 0; i < landmarks.size(); ++i) {
    Landmark& l = landmarks[i];
    std::vector<std::pair<int, Eigen::Vector2d>> obs;
    for (int k = 0; k < K; ++k) {
      Eigen::Vector2d uv;
      double z;
      if (!project(pose_true[k], l.p_w, &uv, &z)) continue;
      if (l.anchor < 0) {
        l.anchor = k;
        l.lambda_true = 1.0 / z;
      }
      uv += px_noise * Eigen::Vector2d(gauss(rng), gauss(rng));
      obs.emplace_back(k, uv);
    }
    if (obs.size() < 2) {
      l.anchor = -1;
      continue;
    }
    l.uv_anchor = obs.front().second;
    inv_depth[i] = l.lambda_true * (1.0 + opt.inverse_depth_perturbation_rel * uni(rng));
    for (size_t o = 1; o < obs.size(); ++o) {
      problem.AddResidualBlock(ReprojectionFactor::Create(l.uv_anchor, obs[o].second, rp), huber,
                               pose[l.anchor].data(), pose[obs[o].first].data(), extrinsic,
                               &inv_depth[i]);
      ++result.num_reprojection;
    }
  }

  // Simulated network: d_mde = (lambda - t) / s with relative noise; the [s, t] block is
  // estimated jointly, as DepthPriorAffineFactor allows.
  result.s_true = 1.0 / 0.8;
  result.t_true = -0.02;
  double affine[2] = {1.0, 0.0};
  std::vector<double> d_mde(landmarks.size(), 0.0);
  for (size_t i = 0; i < landmarks.size(); ++i) {
    if (landmarks[i].anchor < 0) continue;
    const double noisy = landmarks[i].lambda_true * (1.0 + opt.depth_noise_rel * gauss(rng));
    d_mde[i] = (noisy - result.t_true) / result.s_true;
    if (opt.use_depth_priors) {
      problem.AddResidualBlock(DepthPriorAffineFactor::Create(d_mde[i], opt.w_D), nullptr,
                               &inv_depth[i], affine);
      ++result.num_depth_priors;
    }
  }
  // Ordinal pairs: same anchor, nearby in the image, clear margin in the network's output.
  if (opt.use_ordinal) {
    OrdinalHingeParams op;
    op.w_O = opt.w_O;
    for (size_t i = 0; i < landmarks.size(); ++i) {
      for (size_t j = 0; j < landmarks.size(); ++j) {
        if (i == j || landmarks[i].anchor < 0 || landmarks[i].anchor != landmarks[j].anchor)
          continue;
        if ((landmarks[i].uv_anchor - landmarks[j].uv_anchor).norm() * focal > 150.0) continue;
        if (!(d_mde[i] - d_mde[j] > 0.05 * std::max(d_mde[i], d_mde[j]))) continue;
        problem.AddResidualBlock(OrdinalHingeFactor::Create(op), nullptr, &inv_depth[i],
                                 &inv_depth[j]);
        ++result.num_ordinal;
      }
    }
  }

  auto position_rmse = [&]() {
    double s = 0;
    for (int k = 0; k < K; ++k)
      for (int a = 0; a < 3; ++a) s += std::pow(pose[k][a] - pose_true[k][a], 2);
    return std::sqrt(s / K);
  };
  auto inverse_depth_rel_rmse = [&]() {
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < landmarks.size(); ++i) {
      if (landmarks[i].anchor < 0) continue;
      s += std::pow(inv_depth[i] / landmarks[i].lambda_true - 1.0, 2);
      ++n;
    }
    return std::sqrt(s / std::max(n, 1));
  };
  result.position_rmse_initial_m = position_rmse();
  result.inverse_depth_rel_rmse_initial = inverse_depth_rel_rmse();

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = 50;
  so.num_threads = 1;
  so.minimizer_progress_to_stdout = opt.verbose;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.solver_report = summary.BriefReport();

  result.position_rmse_final_m = position_rmse();
  result.inverse_depth_rel_rmse_final = inverse_depth_rel_rmse();
  double v2 = 0;
  for (int k = 0; k < K; ++k) {
    const Eigen::Quaterniond q(pose[k][6], pose[k][3], pose[k][4], pose[k][5]);
    const Eigen::Quaterniond qt(pose_true[k][6], pose_true[k][3], pose_true[k][4],
                                pose_true[k][5]);
    result.rotation_max_final_deg = std::max(
        result.rotation_max_final_deg, LogQ(Eigen::Quaterniond(qt.conjugate() * q)).norm() * 180.0 / M_PI);
    for (int a = 0; a < 3; ++a) v2 += std::pow(sb[k][a] - sb_true[k][a], 2);
  }
  result.velocity_rmse_final = std::sqrt(v2 / K);
  result.s_est = affine[0];
  result.t_est = affine[1];
  return result;
}

}  // namespace mdevio::demo
