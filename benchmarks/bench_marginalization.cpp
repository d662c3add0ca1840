// Cost of one window slide's marginalization (marginalization.h) and of
// evaluating the resulting prior (marginalization_prior_factor.h).
//
// The window is VINS-Mono-like: 10 frames (pose 7 + speed_bias 9 each), one
// camera-IMU extrinsic, F features anchored in frame 0 and seen in 3 later
// frames each. The slide removes pose0, speed_bias0 and the F inverse depths;
// the residuals touching them are one 15-dim IMU-like residual (pose0, sb0,
// pose1, sb1), 3F 2-dim reprojection-like residuals (pose0, pose_j, extrinsic,
// lambda) and the previous prior (all poses, sb0, extrinsic).
//
// The IMU and reprojection stand-ins are affine in the ambient parameters with
// fixed random Jacobians: the real factors are benchmarked in bench_imu and
// bench_visual_factors, so this measures the marginalization itself
// (evaluation plumbing, accumulation of H, two eigendecompositions, Schur).
//
// BM_MarginalizeHandheldWindow is the estimator's actual slide (see
// RealisticWindow below): real ReprojectionFactors over a simulated scene with
// Huber loss, tracks of 1-6 later frames, and a previous prior over the window.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <ceres/loss_function.h>

#include "mdevio/factors/marginalization.h"
#include "mdevio/factors/marginalization_prior_factor.h"
#include "mdevio/factors/reprojection_factor.h"
#include "mdevio/factors/so3.h"

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// r = r0 + Σ A_i x_i with fixed A_i (one per block).
class AffineCost final : public ceres::CostFunction {
 public:
  AffineCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd r0) : A_(std::move(A)), r0_(std::move(r0)) {
    set_num_residuals(static_cast<int>(r0_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, r0_.size());
    r = r0_;
    for (size_t i = 0; i < A_.size(); ++i) {
      r.noalias() += A_[i] * Eigen::Map<const Eigen::VectorXd>(x[i], A_[i].cols());
      if (jacobians != nullptr && jacobians[i] != nullptr)
        Eigen::Map<RowMatrix>(jacobians[i], A_[i].rows(), A_[i].cols()) = A_[i];
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd r0_;
};

Eigen::MatrixXd Random(std::mt19937& rng, int rows, int cols, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) M(i, j) = n(rng);
  return M;
}

struct Window {
  static constexpr int kFrames = 10;
  std::vector<std::vector<double>> pose, sb;
  std::vector<double> ex;
  std::vector<double> lambda;
  std::unique_ptr<AffineCost> imu;
  std::vector<std::unique_ptr<AffineCost>> reproj;
  std::vector<std::vector<double*>> reproj_blocks;
  std::unique_ptr<mdevio::MarginalizationPriorFactor> last_prior;
  std::vector<double*> last_prior_blocks;

  explicit Window(int num_features) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    auto unit_pose = [&] {
      Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
      q.normalize();
      return std::vector<double>{u(rng), u(rng), u(rng), q.x(), q.y(), q.z(), q.w()};
    };
    for (int k = 0; k < kFrames; ++k) {
      pose.push_back(unit_pose());
      sb.emplace_back(9);
      for (double& v : sb.back()) v = 0.1 * u(rng);
    }
    ex = unit_pose();
    lambda.resize(num_features);
    for (double& l : lambda) l = 0.2 + 0.1 * (u(rng) + 1.0);

    imu = std::make_unique<AffineCost>(
        std::vector<Eigen::MatrixXd>{Random(rng, 15, 7, 30.0), Random(rng, 15, 9, 30.0),
                                     Random(rng, 15, 7, 30.0), Random(rng, 15, 9, 30.0)},
        Random(rng, 15, 1, 1.0).col(0));
    std::uniform_int_distribution<int> frame(1, kFrames - 1);
    for (int f = 0; f < num_features; ++f)
      for (int obs = 0; obs < 3; ++obs) {
        reproj.push_back(std::make_unique<AffineCost>(
            std::vector<Eigen::MatrixXd>{Random(rng, 2, 7, 300.0), Random(rng, 2, 7, 300.0),
                                         Random(rng, 2, 7, 30.0), Random(rng, 2, 1, 300.0)},
            Random(rng, 2, 1, 1.0).col(0)));
        reproj_blocks.push_back({pose[0].data(), pose[frame(rng)].data(), ex.data(), &lambda[f]});
      }

    mdevio::LinearizedPrior prior;
    for (int k = 0; k < kFrames; ++k) {
      prior.blocks.push_back(pose[k].data());
      prior.charts.push_back(mdevio::BlockChart::Pose());
    }
    prior.blocks.push_back(sb[0].data());
    prior.charts.push_back(mdevio::BlockChart::Euclidean(9));
    prior.blocks.push_back(ex.data());
    prior.charts.push_back(mdevio::BlockChart::Pose());
    for (size_t i = 0; i < prior.blocks.size(); ++i)
      prior.x0.push_back(Eigen::Map<const Eigen::VectorXd>(prior.blocks[i],
                                                           prior.charts[i].AmbientSize()));
    const int n = prior.TangentDim();
    prior.J = Random(rng, n, n, 10.0);
    prior.r = Random(rng, n, 1, 1.0).col(0);
    last_prior = std::make_unique<mdevio::MarginalizationPriorFactor>(prior);
    last_prior_blocks = prior.blocks;
  }

  mdevio::MarginalizationResult Slide() {
    using mdevio::BlockChart;
    mdevio::Marginalizer m;
    for (int k = 0; k < kFrames; ++k) {
      m.AddParameterBlock(pose[k].data(), BlockChart::Pose(), "pose" + std::to_string(k));
      m.AddParameterBlock(sb[k].data(), BlockChart::Euclidean(9), "sb" + std::to_string(k));
    }
    m.AddParameterBlock(ex.data(), BlockChart::Pose(), "ex");
    for (double& l : lambda) m.AddParameterBlock(&l, BlockChart::Euclidean(1), "lambda");
    m.MarginalizeBlock(pose[0].data());
    m.MarginalizeBlock(sb[0].data());
    for (double& l : lambda) m.MarginalizeBlock(&l);
    m.AddResidualBlock(imu.get(), nullptr, {pose[0].data(), sb[0].data(), pose[1].data(), sb[1].data()});
    for (size_t i = 0; i < reproj.size(); ++i)
      m.AddResidualBlock(reproj[i].get(), nullptr, reproj_blocks[i]);
    m.AddResidualBlock(last_prior.get(), nullptr, last_prior_blocks);
    return m.Marginalize();
  }
};

void BM_MarginalizeVinsWindow(benchmark::State& state) {
  Window w(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    mdevio::MarginalizationResult res = w.Slide();
    benchmark::DoNotOptimize(res.prior.J.data());
  }
  const mdevio::MarginalizationResult res = w.Slide();
  state.counters["removed_dim"] = res.marginalized_dim;
  state.counters["kept_dim"] = static_cast<double>(res.H.rows());
  state.counters["prior_rank"] = res.prior.Rank();
}
BENCHMARK(BM_MarginalizeVinsWindow)->Arg(50)->Arg(100)->Unit(benchmark::kMicrosecond);

// The sliding-window estimator's slide on a handheld-like sequence
// (backend/src/sliding_window_estimator.cpp, MarginalizeOldest): 10 keyframes
// 0.12 m apart with a few degrees of rotation each, the camera-IMU extrinsic,
// F features anchored in frame 0 at 2-10 m, each tracked contiguously into
// the next 1-6 frames (so some are seen only once more), observed with
// 1.5 px noise and 5 % outliers of ~8 px, every reprojection under
// Huber(1.0) like the estimator's. The removed residuals are one IMU-like
// 15-dim residual (pose0, sb0, pose1, sb1), the reprojections of the
// anchored features, and the previous prior over all poses, sb0..sb{P-1} and
// the extrinsic (kept dimension 54 + 9 (P-1) + 6 + 9 for sb1 if P < 2).
struct RealisticWindow {
  static constexpr int kFrames = 10;
  std::vector<std::vector<double>> pose, sb;
  std::vector<double> ex;
  std::vector<double> lambda;
  std::unique_ptr<AffineCost> imu;
  std::vector<std::unique_ptr<mdevio::ReprojectionFactor>> reproj;
  std::vector<std::vector<double*>> reproj_blocks;
  ceres::HuberLoss huber{1.0};
  std::unique_ptr<mdevio::MarginalizationPriorFactor> last_prior;
  std::vector<double*> last_prior_blocks;

  RealisticWindow(int num_features, int prior_speed_biases) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::normal_distribution<double> noise(0.0, 1.5 / 460.0);  // 1.5 px on the plane
    auto to_vec = [](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
      return std::vector<double>{p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    };
    std::vector<Eigen::Vector3d> p_wb;
    std::vector<Eigen::Quaterniond> q_wb;
    for (int k = 0; k < kFrames; ++k) {
      p_wb.emplace_back(0.12 * k, 0.03 * std::sin(0.7 * k), 0.02 * k);
      q_wb.push_back(mdevio::ExpQ(Eigen::Vector3d(0.02 * std::sin(k), 0.03 * k, 0.01 * k)));
      pose.push_back(to_vec(p_wb.back(), q_wb.back()));
      sb.emplace_back(9);
      for (double& v : sb.back()) v = 0.1 * u(rng);
    }
    // Camera looks along body x (a typical IMU mounting), 5 cm lever arm.
    const Eigen::Quaterniond q_bc(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
    const Eigen::Vector3d p_bc(0.05, 0.0, 0.02);
    ex = to_vec(p_bc, q_bc);

    imu = std::make_unique<AffineCost>(
        std::vector<Eigen::MatrixXd>{Random(rng, 15, 7, 30.0), Random(rng, 15, 9, 30.0),
                                     Random(rng, 15, 7, 30.0), Random(rng, 15, 9, 30.0)},
        Random(rng, 15, 1, 1.0).col(0));
    std::uniform_int_distribution<int> track(1, 6);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    lambda.resize(num_features);
    auto camera = [&](int k) {  // T_w_c of frame k
      return std::make_pair(Eigen::Vector3d(p_wb[k] + q_wb[k] * p_bc), q_wb[k] * q_bc);
    };
    for (int f = 0; f < num_features; ++f) {
      const Eigen::Vector2d pts0(0.6 * u(rng), 0.45 * u(rng));
      const double depth = 2.0 + 8.0 * unit(rng);
      lambda[f] = 1.0 / depth;
      const auto [p_wc0, q_wc0] = camera(0);
      const Eigen::Vector3d P_w = p_wc0 + q_wc0 * (depth * pts0.homogeneous());
      const int last = std::min(kFrames - 1, track(rng));
      for (int k = 1; k <= last; ++k) {
        const auto [p_wc, q_wc] = camera(k);
        const Eigen::Vector3d P_c = q_wc.conjugate() * (P_w - p_wc);
        Eigen::Vector2d pts = P_c.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
        if (unit(rng) < 0.05) pts += Eigen::Vector2d(8.0 / 460.0, -6.0 / 460.0);
        reproj.push_back(std::make_unique<mdevio::ReprojectionFactor>(pts0, pts));
        reproj_blocks.push_back({pose[0].data(), pose[k].data(), ex.data(), &lambda[f]});
      }
    }

    mdevio::LinearizedPrior prior;
    for (int k = 0; k < kFrames; ++k) {
      prior.blocks.push_back(pose[k].data());
      prior.charts.push_back(mdevio::BlockChart::Pose());
    }
    for (int k = 0; k < prior_speed_biases; ++k) {
      prior.blocks.push_back(sb[k].data());
      prior.charts.push_back(mdevio::BlockChart::Euclidean(9));
    }
    prior.blocks.push_back(ex.data());
    prior.charts.push_back(mdevio::BlockChart::Pose());
    for (size_t i = 0; i < prior.blocks.size(); ++i)
      prior.x0.push_back(Eigen::Map<const Eigen::VectorXd>(prior.blocks[i],
                                                           prior.charts[i].AmbientSize()));
    const int n = prior.TangentDim();
    prior.J = Random(rng, n, n, 10.0);
    prior.r = Random(rng, n, 1, 1.0).col(0);
    last_prior = std::make_unique<mdevio::MarginalizationPriorFactor>(prior);
    last_prior_blocks = prior.blocks;
  }

  // Declares blocks and residuals in the order the estimator does (one pass
  // over the residuals, each block on first use), then marginalizes.
  mdevio::MarginalizationResult Slide(mdevio::MarginalizationOptions options = {}) {
    using mdevio::BlockChart;
    mdevio::Marginalizer m(options);
    auto declare = [&](const std::vector<double*>& blocks) {
      for (double* b : blocks) {
        const bool is_pose = b == ex.data() || std::any_of(pose.begin(), pose.end(), [&](auto& p) {
          return p.data() == b;
        });
        const bool is_sb = std::any_of(sb.begin(), sb.end(), [&](auto& s) { return s.data() == b; });
        m.AddParameterBlock(b, is_pose ? BlockChart::Pose()
                                       : BlockChart::Euclidean(is_sb ? 9 : 1));
      }
    };
    const std::vector<double*> imu_blocks = {pose[0].data(), sb[0].data(), pose[1].data(),
                                             sb[1].data()};
    declare(imu_blocks);
    m.AddResidualBlock(imu.get(), nullptr, imu_blocks);
    for (size_t i = 0; i < reproj.size(); ++i) {
      declare(reproj_blocks[i]);
      m.AddResidualBlock(reproj[i].get(), &huber, reproj_blocks[i]);
    }
    declare(last_prior_blocks);
    m.AddResidualBlock(last_prior.get(), nullptr, last_prior_blocks);
    m.MarginalizeBlock(pose[0].data());
    m.MarginalizeBlock(sb[0].data());
    for (double& l : lambda) m.MarginalizeBlock(&l);
    return m.Marginalize();
  }
};

// Args: anchored features, speed_bias blocks in the previous prior.
void BM_MarginalizeHandheldWindow(benchmark::State& state) {
  RealisticWindow w(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state) {
    mdevio::MarginalizationResult res = w.Slide();
    benchmark::DoNotOptimize(res.prior.J.data());
  }
  const mdevio::MarginalizationResult res = w.Slide();
  state.counters["removed_dim"] = res.marginalized_dim;
  state.counters["kept_dim"] = static_cast<double>(res.H.rows());
  state.counters["prior_rank"] = res.prior.Rank();
  state.counters["residuals"] = static_cast<double>(w.reproj.size() + 2);
  state.counters["block_elim"] = res.block_elimination ? 1 : 0;  // fast path taken
}
BENCHMARK(BM_MarginalizeHandheldWindow)
    ->Args({80, 3})
    ->Args({100, 10})
    ->Unit(benchmark::kMicrosecond);

void BM_PriorFactor(benchmark::State& state, bool with_jacobians) {
  Window w(50);
  const mdevio::MarginalizationResult res = w.Slide();
  const mdevio::MarginalizationPriorFactor factor(res.prior);
  Eigen::VectorXd r(factor.num_residuals());
  std::vector<RowMatrix> J;
  std::vector<double*> J_ptrs;
  for (int s : factor.parameter_block_sizes()) J.emplace_back(factor.num_residuals(), s);
  for (auto& j : J) J_ptrs.push_back(j.data());
  // Evaluate away from x0 so the rotation terms are not trivially zero.
  for (double* b : res.prior.blocks) b[3] += 0.01;  // every kept block has >= 7 entries
  for (auto _ : state) {
    factor.Evaluate(res.prior.blocks.data(), r.data(), with_jacobians ? J_ptrs.data() : nullptr);
    benchmark::DoNotOptimize(r.data());
    benchmark::ClobberMemory();
  }
  state.counters["residuals"] = factor.num_residuals();
  state.counters["blocks"] = static_cast<double>(factor.parameter_block_sizes().size());
}
BENCHMARK_CAPTURE(BM_PriorFactor, residual, false);
BENCHMARK_CAPTURE(BM_PriorFactor, residual_and_jacobians, true);

}  // namespace

BENCHMARK_MAIN();
