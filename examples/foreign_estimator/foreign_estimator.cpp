// The project's depth priors in someone else's estimator (README "From VINS-Mono"). The
// estimator here stands for a VINS-Mono-style one: it owns its ceres::Problem
// and its parameter blocks, pose [p q] 7, speed-bias [v ba bg] 9, inverse depth 1 in the
// anchor camera, and solves IMU + reprojection factors. On top of that it takes from mdevio:
//   1. depth::AffineAlignment: (s, t) of the network from triangulated-vs-network inverse
//      depths of the tracks whose geometry is good (rays spanning min_ray_angle_deg);
//   2. depth::GateWeight: each track's weight from the spread of its aligned predictions over
//      the frames that saw it, carried to the anchor camera;
//   3. DepthPriorFactor (s, t held constant) and OrdinalHingeFactor on the inverse depths.
// factor_graph_demo shows the other path, [s, t] estimated jointly with DepthPriorAffineFactor.
//
// Simulated window: forward motion, 8 keyframes, 1 px noise; network = an unknown affine map of
// the true inverse depth with correlated and per-frame noise, flickering tracks (the gate's
// case) and biased ones (RANSAC's case). Exit 1 unless both solves converge and the priors
// reduce the inverse-depth error.   foreign_estimator [--seed N]
// Measured, seed 3 (default): inverse-depth error 26.9 % -> 17.4 %, position RMSE 1.1 -> 3.2 mm;
// seeds 1-10: 17-29 % -> 12-19 %, position RMSE -1 to +20 mm. The project's Estimator also
// applies DepthPriorOptions::geometric_check and complement_geometry, which this example omits.
// Test: ctest -R foreign_estimator_example (tests/examples).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <utility>

#include "factor_graph_demo.h"  // AnalyticTrajectory
#include "mdevio/depth/affine_alignment.h"
#include "mdevio/depth/variance_gate.h"

namespace {

using Pose = std::array<double, 7>;  // para_Pose: px py pz qx qy qz qw
Eigen::Vector3d P(const Pose& T) { return {T[0], T[1], T[2]}; }
Eigen::Quaterniond Q(const Pose& T) { return {T[6], T[3], T[4], T[5]}; }

struct Track {
  Eigen::Vector3d p_w;
  int anchor = -1;
  double lambda_true = 0;                        // in the anchor camera
  std::vector<std::pair<int, Eigen::Vector2d>> obs;  // (keyframe, normalized point)
  std::vector<double> d;                         // network value in each observing frame
};

Eigen::Vector3d Ray(const Eigen::Vector2d& uv) { return {uv.x(), uv.y(), 1.0}; }
// World point of the normalized point uv at inverse depth lambda in the camera of body pose T.
Eigen::Vector3d ToWorld(const Pose& T, const Pose& ex, const Eigen::Vector2d& uv, double lambda) {
  return Q(T) * (Q(ex) * (Ray(uv) / lambda) + P(ex)) + P(T);
}
Eigen::Vector3d ToCamera(const Pose& T, const Pose& ex, const Eigen::Vector3d& p_w) {
  return Q(ex).conjugate() * (Q(T).conjugate() * (p_w - P(T)) - P(ex));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 1 && (argc != 3 || std::strcmp(argv[1], "--seed"))) {
    std::fprintf(stderr, "usage: %s [--seed N]\n", argv[0]);
    return 2;
  }
  const unsigned seed = argc == 3 ? static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10)) : 3;
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const mdevio::demo::AnalyticTrajectory traj;
  const Eigen::Vector3d gravity(0, 0, -9.81);
  const int K = 8;
  const double focal = 460.0, pixel_sigma = 1.0;
  const double s_net = 2.0, t_net = 0.05;  // network d = s_net * lambda + t_net (unknown)

  // Camera along body x, like factor_graph_demo. para_Ex_Pose, held constant.
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Quaterniond q_b_c(R_b_c);
  Pose ex = {0.05, 0.02, -0.01, q_b_c.x(), q_b_c.y(), q_b_c.z(), q_b_c.w()};

  // IMU at 200 Hz with the white noise ImuNoiseParams' defaults assume; keyframes at 10 Hz.
  const int64_t dt_imu = 5'000'000, dt_kf = 100'000'000;
  const mdevio::ImuNoiseParams noise;
  const double acc_sigma = noise.acc_n * std::sqrt(200.0);  // per sample: density * sqrt(rate)
  const double gyr_sigma = noise.gyr_n * std::sqrt(200.0);
  std::vector<mdevio::ImuSample> imu;
  for (int64_t t = 0; t <= dt_kf * (K - 1); t += dt_imu) {
    const double ts = 1e-9 * static_cast<double>(t);
    mdevio::ImuSample s;
    s.t_ns = t;
    s.acc = traj.Orientation(ts).conjugate() * (traj.Acceleration(ts) - gravity);
    s.gyr = traj.BodyRate(ts);
    for (int a = 0; a < 3; ++a) {
      s.acc[a] += acc_sigma * gauss(rng);
      s.gyr[a] += gyr_sigma * gauss(rng);
    }
    imu.push_back(s);
  }
  std::vector<Pose> pose_true(K), pose(K);
  std::vector<std::array<double, 9>> sb_true(K), sb(K);  // para_SpeedBias: v ba bg
  for (int k = 0; k < K; ++k) {
    const Eigen::Vector3d p = traj.Position(0.1 * k), v = traj.Velocity(0.1 * k);
    const Eigen::Quaterniond q = traj.Orientation(0.1 * k);
    pose_true[k] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    pose[k] = pose_true[k];
    // The estimator's state before this solve: close to the truth (IMU propagation and earlier
    // solves), the new tracks' depths as triangulated (below).
    sb[k] = sb_true[k] = {v.x(), v.y(), v.z(), 0, 0, 0, 0, 0, 0};
    if (k > 0)
      for (int a = 0; a < 3; ++a) pose[k][a] += 0.005 * gauss(rng);
  }

  // Landmarks 4-40 m ahead, each tracked by every keyframe that sees it; the network sees it
  // with a per-track error (correlated over the window) and a per-frame one; 10 % of the tracks
  // flicker (+-25 % per frame), 5 % are 40 % off in every frame.
  std::vector<Track> tracks;
  for (int n = 0; n < 150; ++n) {
    Track tr;
    const double z = 4.0 + 36.0 * uni(rng);
    const Eigen::Vector2d uv0(1.2 * uni(rng) - 0.6, 0.8 * uni(rng) - 0.4);
    tr.p_w = ToWorld(pose_true[0], ex, uv0, 1.0 / z);
    const double bias = uni(rng) < 0.05 ? 0.4 : 0.02 * gauss(rng);
    const double frame_sigma = uni(rng) < 0.1 ? 0.25 : 0.005;
    for (int k = 0; k < K; ++k) {
      const Eigen::Vector3d p_c = ToCamera(pose_true[k], ex, tr.p_w);
      const Eigen::Vector2d uv = p_c.head<2>() / p_c.z();
      if (p_c.z() < 1.0 || uv.cwiseAbs().maxCoeff() > 0.7) continue;
      if (tr.anchor < 0) {
        tr.anchor = k;
        tr.lambda_true = 1.0 / p_c.z();
      }
      tr.obs.emplace_back(k, uv + pixel_sigma / focal * Eigen::Vector2d(gauss(rng), gauss(rng)));
      tr.d.push_back(s_net * (1.0 + bias + frame_sigma * gauss(rng)) / p_c.z() + t_net);
    }
    if (tr.obs.size() >= 3) tracks.push_back(tr);
  }

  // The estimator's own problem (keyframe 0 is the gauge).
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  mdevio::PoseManifold pose_manifold;
  for (int k = 0; k < K; ++k) {
    problem.AddParameterBlock(pose[k].data(), 7, &pose_manifold);
    problem.AddParameterBlock(sb[k].data(), 9);
  }
  problem.SetParameterBlockConstant(pose[0].data());
  problem.AddParameterBlock(ex.data(), 7, &pose_manifold);
  problem.SetParameterBlockConstant(ex.data());
  {
    // Biases near 0 (0.02 m/s^2, 0.002 rad/s), as an initializer leaves them; v stays free.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 9);
    for (int a = 0; a < 3; ++a) A(a, 3 + a) = 50.0, A(3 + a, 6 + a) = 500.0;
    problem.AddResidualBlock(new ceres::NormalPrior(A, Eigen::VectorXd::Zero(9)), nullptr,
                             sb[0].data());
  }
  for (int k = 0; k + 1 < K; ++k)
    problem.AddResidualBlock(
        mdevio::ImuFactor::Create(std::make_shared<mdevio::ImuPreintegration>(
            mdevio::IntegrateImuInterval(imu, k * dt_kf, (k + 1) * dt_kf, noise,
                                         Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()))),
        nullptr, pose[k].data(), sb[k].data(), pose[k + 1].data(), sb[k + 1].data());
  mdevio::ReprojectionParams rp;
  rp.focal_length_px = focal;
  std::vector<double> inv_depth(tracks.size());  // para_Feature
  for (size_t i = 0; i < tracks.size(); ++i) {
    const Track& tr = tracks[i];
    inv_depth[i] = tr.lambda_true * (1.0 + 0.3 * (2.0 * uni(rng) - 1.0));  // as triangulated
    // A far point's inverse depth is barely observed along the forward motion, and a
    // Gauss-Newton step can take it through 0, where ReprojectionFactor refuses to evaluate;
    // every such trial step shrinks the trust region, until the solve stops with cost ~1e5
    // (~600 at its optimum). VINS-Mono drops negative depths after the solve; within it, a
    // lower bound (z <= 1 km) keeps the steps evaluable.
    problem.AddParameterBlock(&inv_depth[i], 1);
    problem.SetParameterLowerBound(&inv_depth[i], 0, 1e-3);
    for (size_t o = 1; o < tr.obs.size(); ++o)
      problem.AddResidualBlock(
          mdevio::ReprojectionFactor::Create(tr.obs[0].second, tr.obs[o].second, rp),
          new ceres::HuberLoss(1.0), pose[tr.anchor].data(), pose[tr.obs[o].first].data(),
          ex.data(), &inv_depth[i]);
  }

  auto errors = [&](double* lambda_rel_rmse, double* position_rmse) {
    double e = 0, p = 0;
    for (size_t i = 0; i < tracks.size(); ++i)
      e += std::pow(inv_depth[i] / tracks[i].lambda_true - 1.0, 2);
    for (int k = 0; k < K; ++k) p += (P(pose[k]) - P(pose_true[k])).squaredNorm();
    *lambda_rel_rmse = std::sqrt(e / tracks.size());
    *position_rmse = std::sqrt(p / K);
  };
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = 100;
  // The cost of the true state, to show that the solve without priors reaches its optimum
  // (the values swapped in place: the problem holds pointers into them).
  auto swap_truth = [&] {
    std::swap_ranges(pose.begin(), pose.end(), pose_true.begin());
    std::swap_ranges(sb.begin(), sb.end(), sb_true.begin());
    for (size_t i = 0; i < tracks.size(); ++i) std::swap(inv_depth[i], tracks[i].lambda_true);
  };
  double cost_true = 0;
  swap_truth();
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost_true, nullptr, nullptr, nullptr);
  swap_truth();
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  std::printf("without priors: %s (true state: cost %.1f)\n", summary.BriefReport().c_str(),
              cost_true);
  bool converged = summary.termination_type == ceres::CONVERGENCE;
  double lambda_err0, pos_err0;
  errors(&lambda_err0, &pos_err0);

  // 1. Alignment on the tracks whose rays (anchor to last observation) span enough angle.
  mdevio::depth::DepthPriorOptions dopt;  // the project's defaults: gate, w_D, w_O, eta, ...
  dopt.alignment.per_frame = false;       // one (s, t) for the window: one simulated network
  // The paper's w_D = 300 (sigma 0.06 1/m) is meant for real networks; this one is good to
  // ~0.005 1/m at 10 m, so it earns more weight (sigma 0.01 1/m).
  dopt.w_D = 1e4;
  std::vector<mdevio::depth::DepthCorrespondence> corr;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const Track& tr = tracks[i];
    const Eigen::Vector3d r0 = Q(pose[tr.anchor]) * Q(ex) * Ray(tr.obs.front().second);
    const Eigen::Vector3d r1 = Q(pose[tr.obs.back().first]) * Q(ex) * Ray(tr.obs.back().second);
    if (std::acos(r0.normalized().dot(r1.normalized())) * 180 / M_PI >=
        dopt.alignment.min_ray_angle_deg)
      corr.push_back({tr.d.front(), inv_depth[i]});
  }
  mdevio::depth::AffineAlignment align(dopt.alignment);
  const mdevio::depth::AffineFit fit = align.Update(corr);
  std::printf("alignment: %d of %d correspondences inliers, lambda = %.3f d + %.4f (true %.3f, "
              "%.4f)%s%s\n",
              fit.num_inliers, fit.num_correspondences, align.s(), align.t(), 1 / s_net,
              -t_net / s_net, fit.ok ? "" : ", refused: ", fit.refused.c_str());
  if (!fit.ok) return 1;

  // 2.-3. Gate and priors. Each frame's aligned prediction is carried to the anchor camera along
  // the frame's ray at the current poses, so that all of a track's predictions are comparable.
  int num_priors = 0, num_gated = 0, num_ordinal = 0;
  const mdevio::OrdinalHingeParams op{dopt.w_O, dopt.eps_ratio};
  for (size_t i = 0; i < tracks.size(); ++i) {
    const Track& tr = tracks[i];
    std::vector<double> aligned;
    for (size_t o = 0; o < tr.obs.size(); ++o) {
      const double lambda_o = align.Apply(tr.d[o]);
      const Eigen::Vector3d p_w = ToWorld(pose[tr.obs[o].first], ex, tr.obs[o].second, lambda_o);
      aligned.push_back(lambda_o > 0 ? 1.0 / ToCamera(pose[tr.anchor], ex, p_w).z()
                                     : std::numeric_limits<double>::quiet_NaN());
    }
    const double w_gate = mdevio::depth::GateWeight(aligned, dopt);
    if (w_gate <= 0.0) {
      ++num_gated;
      continue;
    }
    problem.AddResidualBlock(
        mdevio::DepthPriorFactor::Create(tr.d.front(), align.s(), align.t(), dopt.w_D, w_gate),
        new ceres::HuberLoss(dopt.depth_huber), &inv_depth[i]);
    ++num_priors;
    // Ordinal pairs: same anchor, near in the image, a clear margin in the anchor's network map.
    int pairs = 0;
    for (size_t j = 0; j < tracks.size() && pairs < dopt.max_pairs_per_feature; ++j) {
      const Track& tj = tracks[j];
      const double di = tr.d.front(), dj = tj.d.front();
      if (j == i || tj.anchor != tr.anchor || !(di - dj > dopt.eta * std::max(di, dj)) ||
          (tj.obs[0].second - tr.obs[0].second).norm() * focal > dopt.tau_dist_px)
        continue;
      problem.AddResidualBlock(mdevio::OrdinalHingeFactor::Create(op), nullptr, &inv_depth[i],
                               &inv_depth[j]);
      ++num_ordinal;
      ++pairs;
    }
  }
  ceres::Solve(so, &problem, &summary);
  std::printf("with priors:    %s\n", summary.BriefReport().c_str());
  converged = converged && summary.termination_type == ceres::CONVERGENCE;
  double lambda_err1, pos_err1;
  errors(&lambda_err1, &pos_err1);

  std::printf("%zu tracks, %d depth priors (%d gated out), %d ordinal hinges\n", tracks.size(),
              num_priors, num_gated, num_ordinal);
  std::printf("inverse-depth error (relative RMSE): %.2f %% without priors, %.2f %% with\n",
              100 * lambda_err0, 100 * lambda_err1);
  std::printf("position RMSE:                       %.4f m without priors, %.4f m with\n",
              pos_err0, pos_err1);
  return converged && lambda_err1 < lambda_err0 ? 0 : 1;
}
