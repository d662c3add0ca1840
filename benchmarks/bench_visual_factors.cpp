// Microbenchmarks of the visual and depth factors: residual only and residual
// plus all Jacobians, analytic against AutoDiff of the same residual.
//
// Each benchmark cycles through 64 precomputed, realistic linearization points
// (different cost-function objects and parameter blocks), called through the
// virtual CostFunction::Evaluate exactly as Ceres calls them, so the numbers
// include the call and do not profit from one point sitting in registers.
// Run: build/benchmarks/bench_visual_factors --benchmark_repetitions=3
//      --benchmark_report_aggregates_only=true
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <benchmark/benchmark.h>
#include <ceres/cost_function.h>

#include "mdevio/factors/depth_prior_factor.h"
#include "mdevio/factors/ordinal_hinge_factor.h"
#include "mdevio/factors/reprojection_factor.h"
#include "mdevio/factors/reprojection_td_factor.h"
#include "mdevio/factors/so3.h"

namespace {

constexpr int kNumSamples = 64;

// One linearization point: its blocks, both cost functions, Jacobian buffers.
struct Sample {
  std::vector<std::vector<double>> blocks;
  std::unique_ptr<ceres::CostFunction> analytic, autodiff;
  std::vector<const double*> params;
  std::vector<std::vector<double>> J;
  std::vector<double*> J_ptrs;
  std::vector<double> residual;

  void Finish() {
    for (const auto& b : blocks) params.push_back(b.data());
    const auto& sizes = analytic->parameter_block_sizes();
    const int m = analytic->num_residuals();
    for (int s : sizes) J.emplace_back(static_cast<size_t>(m * s));
    for (auto& j : J) J_ptrs.push_back(j.data());
    residual.resize(m);
  }
};

std::vector<double> PoseBlock(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

// Two views of a point 1-20 m away, as in the unit tests: random body poses,
// non-identity extrinsic, 0.1-1 m baseline, up to ~0.3 rad relative rotation.
struct TwoViews {
  std::vector<double> pose_i, pose_j, T_b_c;
  double lambda;
  Eigen::Vector2d pts_i, pts_j;
};

TwoViews RandomTwoViews(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  auto random_q = [&] { return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized(); };
  const Eigen::Quaterniond q_b_c = random_q();
  const Eigen::Vector3d p_b_c = 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Quaterniond q_w_bi = random_q();
  const Eigen::Vector3d p_w_bi = 5.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Quaterniond q_w_ci = q_w_bi * q_b_c;
  const Eigen::Vector3d p_w_ci = q_w_bi * p_b_c + p_w_bi;
  const double z = 1.0 + 9.5 * (u(rng) + 1.0);
  const Eigen::Vector3d p_ci(0.5 * z * u(rng), 0.5 * z * u(rng), z);
  const Eigen::Vector3d p_w = q_w_ci * p_ci + p_w_ci;
  Eigen::Quaterniond q_w_cj;
  Eigen::Vector3d p_w_cj, p_cj;
  do {
    p_w_cj = p_w_ci + (0.1 + 0.45 * (u(rng) + 1.0)) *
                          Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    q_w_cj = q_w_ci * mdevio::ExpQ(Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)));
    p_cj = q_w_cj.conjugate() * (p_w - p_w_cj);
  } while (!(p_cj.z() > 1.0));
  const Eigen::Quaterniond q_w_bj = q_w_cj * q_b_c.conjugate();
  const Eigen::Vector3d p_w_bj = p_w_cj - q_w_bj * p_b_c;
  TwoViews v;
  v.pose_i = PoseBlock(q_w_bi, p_w_bi);
  v.pose_j = PoseBlock(q_w_bj, p_w_bj);
  v.T_b_c = PoseBlock(q_b_c, p_b_c);
  v.lambda = 1.0 / z;
  v.pts_i = p_ci.head<2>() / z;
  v.pts_j = p_cj.head<2>() / p_cj.z() + Eigen::Vector2d(u(rng), u(rng)) * (2.0 / 460.0);
  return v;
}

std::vector<Sample> MakeReprojection() {
  std::mt19937 rng(7);
  std::vector<Sample> out(kNumSamples);
  for (Sample& s : out) {
    TwoViews v = RandomTwoViews(rng);
    s.blocks = {v.pose_i, v.pose_j, v.T_b_c, {v.lambda}};
    s.analytic.reset(mdevio::ReprojectionFactor::Create(v.pts_i, v.pts_j));
    s.autodiff.reset(mdevio::ReprojectionResidual::Create(v.pts_i, v.pts_j));
    s.Finish();
  }
  return out;
}

std::vector<Sample> MakeReprojectionTd() {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Sample> out(kNumSamples);
  for (Sample& s : out) {
    TwoViews v = RandomTwoViews(rng);
    const mdevio::TimedObservation oi{v.pts_i, 0.5 * Eigen::Vector2d(u(rng), u(rng)), 0.001};
    const mdevio::TimedObservation oj{v.pts_j, 0.5 * Eigen::Vector2d(u(rng), u(rng)), -0.002};
    s.blocks = {v.pose_i, v.pose_j, v.T_b_c, {v.lambda}, {0.01 * u(rng)}};
    s.analytic.reset(mdevio::ReprojectionTdFactor::Create(oi, oj));
    s.autodiff.reset(mdevio::ReprojectionTdResidual::Create(oi, oj));
    s.Finish();
  }
  return out;
}

std::vector<Sample> MakeDepthPrior() {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Sample> out(kNumSamples);
  for (Sample& s : out) {
    const double d_mde = u(rng), sc = 0.5 + u(rng), t = 0.1 * u(rng), w_gate = u(rng);
    s.blocks = {{0.05 + u(rng)}};
    s.analytic.reset(mdevio::DepthPriorFactor::Create(d_mde, sc, t, 300.0, w_gate));
    s.autodiff.reset(mdevio::DepthPriorResidual::Create(d_mde, sc, t, 300.0, w_gate));
    s.Finish();
  }
  return out;
}

std::vector<Sample> MakeDepthPriorAffine() {
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Sample> out(kNumSamples);
  for (Sample& s : out) {
    const double d_mde = u(rng), w_gate = u(rng);
    s.blocks = {{0.05 + u(rng)}, {0.5 + u(rng), 0.1 * u(rng)}};
    s.analytic.reset(mdevio::DepthPriorAffineFactor::Create(d_mde, 300.0, w_gate));
    s.autodiff.reset(mdevio::DepthPriorAffineResidual::Create(d_mde, 300.0, w_gate));
    s.Finish();
  }
  return out;
}

std::vector<Sample> MakeOrdinalHinge() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::vector<Sample> out(kNumSamples);
  for (Sample& s : out) {
    // Half violated, half satisfied, in random order: both branches are timed.
    s.blocks = {{u(rng)}, {u(rng)}};
    s.analytic.reset(mdevio::OrdinalHingeFactor::Create());
    s.autodiff.reset(mdevio::OrdinalHingeResidual::Create());
    s.Finish();
  }
  return out;
}

void BM_Factor(benchmark::State& state, std::vector<Sample> (*make)(), bool autodiff,
               bool with_jacobians) {
  std::vector<Sample> samples = make();
  size_t k = 0;
  for (auto _ : state) {
    Sample& s = samples[k];
    const ceres::CostFunction& f = autodiff ? *s.autodiff : *s.analytic;
    const bool ok =
        f.Evaluate(s.params.data(), s.residual.data(), with_jacobians ? s.J_ptrs.data() : nullptr);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(s.residual.data());
    if (with_jacobians) benchmark::DoNotOptimize(s.J_ptrs.data());
    benchmark::ClobberMemory();
    k = (k + 1) % samples.size();
  }
}

#define MDEVIO_VISUAL_BENCH(name, make)                                      \
  BENCHMARK_CAPTURE(BM_Factor, name##_analytic_residual, make, false, false); \
  BENCHMARK_CAPTURE(BM_Factor, name##_autodiff_residual, make, true, false);  \
  BENCHMARK_CAPTURE(BM_Factor, name##_analytic_jacobians, make, false, true); \
  BENCHMARK_CAPTURE(BM_Factor, name##_autodiff_jacobians, make, true, true)

MDEVIO_VISUAL_BENCH(reprojection, MakeReprojection);
MDEVIO_VISUAL_BENCH(reprojection_td, MakeReprojectionTd);
MDEVIO_VISUAL_BENCH(depth_prior, MakeDepthPrior);
MDEVIO_VISUAL_BENCH(depth_prior_affine, MakeDepthPriorAffine);
MDEVIO_VISUAL_BENCH(ordinal_hinge, MakeOrdinalHinge);

}  // namespace

BENCHMARK_MAIN();
