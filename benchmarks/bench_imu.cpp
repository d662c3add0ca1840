// Microbenchmarks of IMU preintegration and the IMU factor (single thread).
//   bench_imu --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// Factor cases use a 0.1 s preintegration at 200 Hz and a state j perturbed
// from the prediction, with the biases of i off the linearization point.
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "mdevio/factors/imu_factor.h"
#include "mdevio/factors/imu_preintegration.h"

namespace mdevio {
namespace {

constexpr int64_t kDt200Hz = 5'000'000;

std::vector<ImuSample> MakeSamples(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<ImuSample> s(n);
  for (int k = 0; k < n; ++k) {
    s[k].t_ns = k * kDt200Hz;
    s[k].acc = Eigen::Vector3d(0.5 * nd(rng), 0.5 * nd(rng), 9.81 + 0.5 * nd(rng));
    s[k].gyr = Eigen::Vector3d(0.3 * nd(rng), 0.3 * nd(rng), 0.3 * nd(rng));
  }
  return s;
}

// Integrate (midpoint deltas + 15x15 Jacobian + covariance), per IMU sample.
void BM_PreintegrationPerSample(benchmark::State& state) {
  const int n = 200;
  const std::vector<ImuSample> s = MakeSamples(n + 1, 1);
  const ImuNoiseParams params;
  const Eigen::Vector3d ba(0.01, 0.02, -0.01), bg(0.001, -0.002, 0.001);
  for (auto _ : state) {
    ImuPreintegration pre(params, s[0].acc, s[0].gyr, ba, bg);
    for (int k = 1; k <= n; ++k) pre.Integrate(0.005, s[k].acc, s[k].gyr);
    const Eigen::Matrix<double, 15, 15> P = pre.covariance();
    benchmark::DoNotOptimize(P.data());
    benchmark::ClobberMemory();
  }
  state.counters["per_sample"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate |
                                benchmark::Counter::kInvert);
}
BENCHMARK(BM_PreintegrationPerSample);

// Re-propagation of a 0.1 s window at 200 Hz (20 steps), including the
// square-root information (Finalize).
void BM_Repropagate100ms(benchmark::State& state) {
  const std::vector<ImuSample> s = MakeSamples(21, 2);
  ImuPreintegration pre = IntegrateImuInterval(s, 0, s.back().t_ns, ImuNoiseParams(),
                                               Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d ba[2] = {Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, 0.1, 0)};
  const Eigen::Vector3d bg(0.01, 0.0, 0.0);
  int k = 0;
  for (auto _ : state) {
    pre.Repropagate(ba[k ^= 1], bg);
    benchmark::DoNotOptimize(pre.sqrt_information().data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Repropagate100ms);

struct FactorFixture {
  std::shared_ptr<ImuPreintegration> pre;
  double pose_i[7], sb_i[9], pose_j[7], sb_j[9];
  double* params[4] = {pose_i, sb_i, pose_j, sb_j};
  double residual[15];
  double J0[15 * 7], J1[15 * 9], J2[15 * 7], J3[15 * 9];
  double* jacobians[4] = {J0, J1, J2, J3};

  FactorFixture() {
    const std::vector<ImuSample> s = MakeSamples(21, 3);
    pre = std::make_shared<ImuPreintegration>(IntegrateImuInterval(
        s, 0, s.back().t_ns, ImuNoiseParams(), Eigen::Vector3d(0.02, -0.01, 0.03),
        Eigen::Vector3d(0.001, 0.002, -0.001)));
    ImuState si;
    si.p_w_b = Eigen::Vector3d(1.0, 2.0, 0.5);
    si.q_w_b = ExpQ(Eigen::Vector3d(0.3, -0.2, 1.0));
    si.v_w = Eigen::Vector3d(0.5, -0.3, 0.1);
    si.ba = Eigen::Vector3d(0.03, -0.02, 0.02);
    si.bg = Eigen::Vector3d(0.002, 0.001, -0.002);
    ImuState sj = pre->Predict(si);
    sj.p_w_b += Eigen::Vector3d(0.01, -0.02, 0.01);
    sj.q_w_b = sj.q_w_b * ExpQ(Eigen::Vector3d(0.01, 0.02, -0.01));
    sj.v_w += Eigen::Vector3d(0.02, 0.01, -0.01);
    Store(si, pose_i, sb_i);
    Store(sj, pose_j, sb_j);
  }
  static void Store(const ImuState& s, double* pose, double* sb) {
    Eigen::Map<Eigen::Matrix<double, 7, 1>> x(pose);
    Eigen::Map<Eigen::Matrix<double, 9, 1>> y(sb);
    x << s.p_w_b, s.q_w_b.normalized().coeffs();
    y << s.v_w, s.ba, s.bg;
  }
};

void RunFactor(benchmark::State& state, const ceres::CostFunction& f, FactorFixture& fx,
               bool with_jacobians) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(fx.params);
    const bool ok = f.Evaluate(fx.params, fx.residual, with_jacobians ? fx.jacobians : nullptr);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(fx.residual);
    benchmark::DoNotOptimize(fx.J1);
    benchmark::ClobberMemory();
  }
}

void BM_ImuFactorAnalyticResidual(benchmark::State& state) {
  FactorFixture fx;
  const ImuFactor f(fx.pre);
  RunFactor(state, f, fx, false);
}
BENCHMARK(BM_ImuFactorAnalyticResidual);

void BM_ImuFactorAnalyticResidualJacobians(benchmark::State& state) {
  FactorFixture fx;
  const ImuFactor f(fx.pre);
  RunFactor(state, f, fx, true);
}
BENCHMARK(BM_ImuFactorAnalyticResidualJacobians);

void BM_ImuFactorAutoDiffResidual(benchmark::State& state) {
  FactorFixture fx;
  std::unique_ptr<ceres::CostFunction> f(ImuResidual::Create(fx.pre));
  RunFactor(state, *f, fx, false);
}
BENCHMARK(BM_ImuFactorAutoDiffResidual);

void BM_ImuFactorAutoDiffResidualJacobians(benchmark::State& state) {
  FactorFixture fx;
  std::unique_ptr<ceres::CostFunction> f(ImuResidual::Create(fx.pre));
  RunFactor(state, *f, fx, true);
}
BENCHMARK(BM_ImuFactorAutoDiffResidualJacobians);

}  // namespace
}  // namespace mdevio

BENCHMARK_MAIN();
