// Marginalization (marginalization.h) and its prior factor
// (marginalization_prior_factor.h):
//  - prior factor: Jacobians vs numeric on the manifold at 20+ random points,
//    value vs an independent Eigen::AngleAxis computation, r(x0) = r_prior,
//    no heap allocation in Evaluate;
//  - linear-Gaussian problem: prior information and mean equal the closed-form
//    marginal (Schur complement of the joint information);
//  - reduced problem (kept blocks + prior) solved by Ceres equals the full
//    solve, for a linear problem and for a pose graph with a Huber edge, also
//    after two successive marginalizations;
//  - robust-loss handling against hand-computed Hessians; eigenvalue
//    thresholding of a gauge freedom; bad input;
//  - the structured fast path (block elimination of independent blocks,
//    Cholesky prior) and the dense path against an independent dense SVD
//    reference on window-shaped problems, full rank and rank-deficient.
#include "mdevio/factors/marginalization.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <random>
#include <string>
#include <vector>

#include <Eigen/SVD>
#include <ceres/autodiff_cost_function.h>
#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include "jacobian_test_utils.h"
#include "mdevio/factors/marginalization_prior_factor.h"
#include "mdevio/factors/pose_manifold.h"
#include "mdevio/factors/so3.h"

// Counts heap allocations on this thread while armed, to check that the prior
// factor's Evaluate allocates nothing.
namespace {
thread_local bool g_count_allocations = false;
thread_local long g_allocations = 0;
}  // namespace
// GCC flags free() of memory from a replaced operator new as mismatched; it is not.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
// Every form is replaced (plain, array, nothrow), so that whatever the library allocates with one
// (std::stable_sort's buffer uses the nothrow form) is freed by the matching one here.
void* operator new(std::size_t n) {
  if (g_count_allocations) ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_count_allocations) ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace mdevio {
namespace {

using test::CheckAgainstNumeric;

// ---------------------------------------------------------------- helpers

Eigen::VectorXd RandomVector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

Eigen::MatrixXd RandomMatrix(std::mt19937& rng, int rows, int cols, double scale) {
  Eigen::MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j) M.col(j) = RandomVector(rng, rows, scale);
  return M;
}

Eigen::Quaterniond RandomRotation(std::mt19937& rng, double max_angle) {
  const Eigen::Vector3d phi = RandomVector(rng, 3, max_angle / std::sqrt(3.0));
  return ExpQ(phi);
}

// x ⊞ δ in the project chart, for checks that must not reuse the code under test.
void ChartPlus(const BlockChart& chart, const double* x, const Eigen::VectorXd& d, double* out) {
  if (chart.kind == BlockChart::Kind::kEuclidean) {
    for (int i = 0; i < chart.ambient_size; ++i) out[i] = x[i] + d[i];
    return;
  }
  const int q_at = chart.kind == BlockChart::Kind::kPose ? 3 : 0;
  for (int i = 0; i < q_at; ++i) out[i] = x[i] + d[i];
  const Eigen::Quaterniond q(x[q_at + 3], x[q_at], x[q_at + 1], x[q_at + 2]);
  const Eigen::Vector3d phi = d.segment<3>(q_at);
  const Eigen::Quaterniond qn =
      q * Eigen::Quaterniond(Eigen::AngleAxisd(phi.norm(), phi.normalized()));
  Eigen::Map<Eigen::Quaterniond>(out + q_at) = qn;
}

// x ⊟ x0 with Eigen::AngleAxis for the rotation (independent of LogQ).
Eigen::VectorXd ChartMinus(const BlockChart& chart, const double* x, const Eigen::VectorXd& x0) {
  Eigen::VectorXd d(chart.TangentSize());
  if (chart.kind == BlockChart::Kind::kEuclidean) {
    for (int i = 0; i < chart.ambient_size; ++i) d[i] = x[i] - x0[i];
    return d;
  }
  const int q_at = chart.kind == BlockChart::Kind::kPose ? 3 : 0;
  for (int i = 0; i < q_at; ++i) d[i] = x[i] - x0[i];
  const Eigen::Quaterniond q(x[q_at + 3], x[q_at], x[q_at + 1], x[q_at + 2]);
  const Eigen::Quaterniond q0(x0[q_at + 3], x0[q_at], x0[q_at + 1], x0[q_at + 2]);
  const Eigen::AngleAxisd aa(q0.conjugate() * q);
  d.segment<3>(q_at) = aa.angle() * aa.axis();
  return d;
}

// r = Σ A_i x_i - z, already whitened; one Euclidean or ambient block per A_i.
class LinearCost final : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd z) : A_(std::move(A)), z_(std::move(z)) {
    set_num_residuals(static_cast<int>(z_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, z_.size());
    r = -z_;
    for (size_t i = 0; i < A_.size(); ++i) {
      r += A_[i] * Eigen::Map<const Eigen::VectorXd>(x[i], A_[i].cols());
      if (jacobians != nullptr && jacobians[i] != nullptr)
        Eigen::Map<test::RowMatrix>(jacobians[i], A_[i].rows(), A_[i].cols()) = A_[i];
    }
    return true;
  }
  const std::vector<Eigen::MatrixXd>& A() const { return A_; }
  const Eigen::VectorXd& z() const { return z_; }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd z_;
};

ceres::Solver::Options TightOptions() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = 200;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  o.logging_type = ceres::SILENT;
  // Start (almost) as Gauss-Newton, so a linear problem is solved in one step.
  o.initial_trust_region_radius = 1e12;
  return o;
}

ceres::Problem::Options NonOwningProblem() {
  ceres::Problem::Options o;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

// ---------------------------------------------------------------- prior factor

struct RandomPrior {
  LinearizedPrior prior;
  std::vector<std::vector<double>> storage;  // current values, one per block
  std::vector<double*> params;
};

// Euclidean(3), Pose, Quaternion, Euclidean(1); rank 10 of 13 tangent dims.
RandomPrior MakeRandomPrior(std::mt19937& rng) {
  RandomPrior rp;
  rp.prior.charts = {BlockChart::Euclidean(3), BlockChart::Pose(), BlockChart::Quaternion(),
                     BlockChart::Euclidean(1)};
  for (const auto& c : rp.prior.charts) {
    Eigen::VectorXd x0 = RandomVector(rng, c.AmbientSize(), 2.0);
    if (c.kind == BlockChart::Kind::kPose)
      x0.tail<4>() = RandomRotation(rng, 3.0).coeffs();
    if (c.kind == BlockChart::Kind::kQuaternion) x0 = RandomRotation(rng, 3.0).coeffs();
    rp.prior.x0.push_back(x0);
    rp.storage.emplace_back(x0.data(), x0.data() + x0.size());
    rp.prior.names.push_back("b" + std::to_string(rp.prior.names.size()));
  }
  for (auto& s : rp.storage) rp.params.push_back(s.data());
  rp.prior.blocks = rp.params;
  rp.prior.J = RandomMatrix(rng, 10, rp.prior.TangentDim(), 3.0);
  rp.prior.r = RandomVector(rng, 10, 1.0);
  return rp;
}

TEST(MarginalizationPriorFactor, JacobiansMatchNumericOnManifoldAt20RandomPoints) {
  std::mt19937 rng(11);
  const PoseManifold pose_manifold;
  const ceres::EigenQuaternionManifold quat_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, &pose_manifold, &quat_manifold,
                                                         nullptr};
  for (int trial = 0; trial < 25; ++trial) {
    RandomPrior rp = MakeRandomPrior(rng);
    const MarginalizationPriorFactor factor(rp.prior);
    // Away from x0: up to 2 m / 1.5 rad per block.
    for (size_t i = 0; i < rp.params.size(); ++i) {
      const BlockChart& c = rp.prior.charts[i];
      const Eigen::VectorXd d = RandomVector(rng, c.TangentSize(), c.kind == BlockChart::Kind::kEuclidean ? 2.0 : 0.85);
      ChartPlus(c, rp.prior.x0[i].data(), d, rp.params[i]);
    }
    // Step 1e-6: central-difference truncation ~1e-12 and round-off ~1e-10 relative to
    // |J| ~ 10, so 1e-7 relative leaves a wide margin and still catches a wrong term.
    EXPECT_TRUE(CheckAgainstNumeric(factor, rp.params, manifolds, 1e-6, 1e-7)) << "trial " << trial;

    // Value against r_prior + J (x ⊟ x0) computed with AngleAxis.
    Eigen::VectorXd delta(rp.prior.TangentDim());
    int off = 0;
    for (size_t i = 0; i < rp.params.size(); ++i) {
      const BlockChart& c = rp.prior.charts[i];
      delta.segment(off, c.TangentSize()) = ChartMinus(c, rp.params[i], rp.prior.x0[i]);
      off += c.TangentSize();
    }
    const Eigen::VectorXd expected = rp.prior.r + rp.prior.J * delta;
    Eigen::VectorXd r(factor.num_residuals());
    ASSERT_TRUE(factor.Evaluate(rp.params.data(), r.data(), nullptr));
    EXPECT_LT((r - expected).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + expected.cwiseAbs().maxCoeff()));
  }
}

TEST(MarginalizationPriorFactor, AtLinearizationPointResidualIsRPrior) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 5; ++trial) {
    RandomPrior rp = MakeRandomPrior(rng);
    const MarginalizationPriorFactor factor(rp.prior);
    Eigen::VectorXd r(factor.num_residuals());
    ASSERT_TRUE(factor.Evaluate(rp.params.data(), r.data(), nullptr));
    EXPECT_LT((r - rp.prior.r).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(MarginalizationPriorFactor, EvaluateDoesNotAllocate) {
  std::mt19937 rng(13);
  RandomPrior rp = MakeRandomPrior(rng);
  const MarginalizationPriorFactor factor(rp.prior);
  Eigen::VectorXd r(factor.num_residuals());
  std::vector<test::RowMatrix> J;
  std::vector<double*> J_ptrs;
  for (int s : factor.parameter_block_sizes()) J.emplace_back(factor.num_residuals(), s);
  for (auto& j : J) J_ptrs.push_back(j.data());
  g_allocations = 0;
  g_count_allocations = true;
  const bool ok = factor.Evaluate(rp.params.data(), r.data(), J_ptrs.data()) &&
                  factor.Evaluate(rp.params.data(), r.data(), nullptr);
  g_count_allocations = false;
  EXPECT_TRUE(ok);
  EXPECT_EQ(g_allocations, 0);
}

TEST(MarginalizationPriorFactor, ZeroQuaternionMakesEvaluateReturnFalse) {
  std::mt19937 rng(14);
  RandomPrior rp = MakeRandomPrior(rng);
  const MarginalizationPriorFactor factor(rp.prior);
  for (int k = 0; k < 4; ++k) rp.params[2][k] = 0.0;
  Eigen::VectorXd r(factor.num_residuals());
  EXPECT_FALSE(factor.Evaluate(rp.params.data(), r.data(), nullptr));
}

TEST(MarginalizationPriorFactor, RejectsEmptyOrInconsistentPrior) {
  std::mt19937 rng(15);
  RandomPrior rp = MakeRandomPrior(rng);
  LinearizedPrior bad = rp.prior;
  bad.J.resize(0, rp.prior.TangentDim());
  bad.r.resize(0);
  EXPECT_THROW(MarginalizationPriorFactor{bad}, std::invalid_argument);
  bad = rp.prior;
  bad.x0[1].resize(6);
  try {
    MarginalizationPriorFactor f(bad);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'b1'"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- linear-Gaussian

// Blocks: xm (3, removed), k1 (2), k2 (4). Residuals whitened by known sigmas.
struct LinearProblem {
  std::vector<double> xm, k1, k2;
  std::vector<std::unique_ptr<LinearCost>> costs;
  std::vector<std::vector<double*>> blocks;   // per cost
  std::vector<bool> touches_xm;
  Eigen::MatrixXd A_joint;  // rows of all whitened residuals, columns [xm k1 k2]
  Eigen::VectorXd z_joint;

  explicit LinearProblem(std::mt19937& rng) : xm(3), k1(2), k2(4) {
    const Eigen::VectorXd x_true = RandomVector(rng, 9, 1.0);
    std::normal_distribution<double> noise(0.0, 1.0);
    auto add = [&](std::vector<int> which, int rows, double sigma) {
      static const int kOff[3] = {0, 3, 5};
      static const int kDim[3] = {3, 2, 4};
      std::vector<Eigen::MatrixXd> A;
      Eigen::VectorXd z = Eigen::VectorXd::Zero(rows);
      std::vector<double*> ptrs;
      Eigen::MatrixXd row_block = Eigen::MatrixXd::Zero(rows, 9);
      for (int w : which) {
        const Eigen::MatrixXd a = RandomMatrix(rng, rows, kDim[w], 1.0) / sigma;
        A.push_back(a);
        z += a * x_true.segment(kOff[w], kDim[w]);
        row_block.middleCols(kOff[w], kDim[w]) = a;
        ptrs.push_back(w == 0 ? xm.data() : (w == 1 ? k1.data() : k2.data()));
      }
      for (int i = 0; i < rows; ++i) z[i] += noise(rng);  // whitened noise is N(0, 1)
      A_joint.conservativeResize(A_joint.rows() + rows, 9);
      A_joint.bottomRows(rows) = row_block;
      z_joint.conservativeResize(z_joint.size() + rows);
      z_joint.tail(rows) = z;
      costs.push_back(std::make_unique<LinearCost>(A, z));
      blocks.push_back(ptrs);
      touches_xm.push_back(which.front() == 0);
    };
    A_joint.resize(0, 9);
    add({0}, 3, 0.1);       // prior on xm
    add({0, 1}, 4, 0.2);    // xm - k1
    add({0, 2}, 3, 0.05);   // xm - k2
    add({1, 2}, 3, 0.3);    // k1 - k2
    add({2}, 4, 0.5);       // prior on k2
    // A linearization point that is not the solution: linear problems do not care.
    const Eigen::VectorXd x_lin = x_true + RandomVector(rng, 9, 0.5);
    std::copy(x_lin.data(), x_lin.data() + 3, xm.begin());
    std::copy(x_lin.data() + 3, x_lin.data() + 5, k1.begin());
    std::copy(x_lin.data() + 5, x_lin.data() + 9, k2.begin());
  }

  Marginalizer MakeMarginalizer(bool all_residuals) {
    Marginalizer m;
    m.AddParameterBlock(xm.data(), BlockChart::Euclidean(3), "xm");
    m.AddParameterBlock(k1.data(), BlockChart::Euclidean(2), "k1");
    m.AddParameterBlock(k2.data(), BlockChart::Euclidean(4), "k2");
    m.MarginalizeBlock(xm.data());
    for (size_t i = 0; i < costs.size(); ++i)
      if (all_residuals || touches_xm[i]) m.AddResidualBlock(costs[i].get(), nullptr, blocks[i]);
    return m;
  }
};

double RelativeMaxError(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return (A - B).cwiseAbs().maxCoeff() / B.cwiseAbs().maxCoeff();
}

TEST(MarginalizationLinear, PriorEqualsClosedFormMarginal) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 5; ++trial) {
    LinearProblem lp(rng);
    const MarginalizationResult res = lp.MakeMarginalizer(/*all_residuals=*/true).Marginalize();
    const Eigen::MatrixXd L = lp.A_joint.transpose() * lp.A_joint;  // joint information
    const Eigen::VectorXd mean = L.ldlt().solve(lp.A_joint.transpose() * lp.z_joint);
    const Eigen::MatrixXd L_marg = L.bottomRightCorner(6, 6) -
                                   L.block(3, 0, 6, 3) * L.topLeftCorner(3, 3).inverse() *
                                       L.block(0, 3, 3, 6);
    ASSERT_EQ(res.prior.Rank(), 6);
    const Eigen::MatrixXd info = res.prior.J.transpose() * res.prior.J;
    EXPECT_LT(RelativeMaxError(info, L_marg), 1e-9);
    EXPECT_LT(RelativeMaxError(res.H, L_marg), 1e-9);

    // Prior mean: x0 + argmin |r + J δ|².
    Eigen::VectorXd x0(6);
    x0 << res.prior.x0[0], res.prior.x0[1];
    const Eigen::VectorXd prior_mean = x0 - info.ldlt().solve(res.prior.J.transpose() * res.prior.r);
    EXPECT_LT(RelativeMaxError(prior_mean, mean.tail(6)), 1e-9)
        << prior_mean.transpose() << "\n" << mean.tail(6).transpose();
  }
}

TEST(MarginalizationLinear, ReducedSolveMatchesFullSolve) {
  std::mt19937 rng(22);
  for (int trial = 0; trial < 3; ++trial) {
    LinearProblem lp(rng);
    const std::vector<double> xm0 = lp.xm, k10 = lp.k1, k20 = lp.k2;

    ceres::Problem full(NonOwningProblem());
    for (size_t i = 0; i < lp.costs.size(); ++i)
      full.AddResidualBlock(lp.costs[i].get(), nullptr, lp.blocks[i]);
    ceres::Solver::Summary summary;
    ceres::Solve(TightOptions(), &full, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable());
    const Eigen::VectorXd k1_full = Eigen::Map<Eigen::VectorXd>(lp.k1.data(), 2);
    const Eigen::VectorXd k2_full = Eigen::Map<Eigen::VectorXd>(lp.k2.data(), 4);

    lp.xm = xm0;  // linearize at the original (non-optimal) point
    lp.k1 = k10;
    lp.k2 = k20;
    const MarginalizationResult res = lp.MakeMarginalizer(/*all_residuals=*/false).Marginalize();
    MarginalizationPriorFactor prior(res.prior);
    ceres::Problem reduced(NonOwningProblem());
    for (size_t i = 0; i < lp.costs.size(); ++i)
      if (!lp.touches_xm[i]) reduced.AddResidualBlock(lp.costs[i].get(), nullptr, lp.blocks[i]);
    reduced.AddResidualBlock(&prior, nullptr, res.prior.blocks);
    ceres::Solve(TightOptions(), &reduced, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable());
    // Exact for a linear problem; 1e-9 covers the solver's convergence.
    EXPECT_LT((Eigen::Map<Eigen::VectorXd>(lp.k1.data(), 2) - k1_full).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((Eigen::Map<Eigen::VectorXd>(lp.k2.data(), 4) - k2_full).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// A 1-D chain with relative measurements only has a translation gauge: the
// Schur complement has a zero eigenvalue, which the threshold must drop.
TEST(MarginalizationLinear, GaugeFreedomIsDroppedByEigenvalueThreshold) {
  double x0 = 0.3, x1 = 1.1, x2 = 2.4;
  auto diff = [](double z) {
    return std::make_shared<LinearCost>(
        std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Constant(1, 1, -10.0),
                                     Eigen::MatrixXd::Constant(1, 1, 10.0)},
        Eigen::VectorXd::Constant(1, 10.0 * z));
  };
  Marginalizer m;
  m.AddParameterBlock(&x0, BlockChart::Euclidean(1), "x0");
  m.AddParameterBlock(&x1, BlockChart::Euclidean(1), "x1");
  m.AddParameterBlock(&x2, BlockChart::Euclidean(1), "x2");
  m.MarginalizeBlock(&x0);
  m.AddResidualBlock(diff(1.0), nullptr, {&x0, &x1});
  m.AddResidualBlock(diff(2.0), nullptr, {&x0, &x2});
  m.AddResidualBlock(diff(1.0), nullptr, {&x1, &x2});
  const MarginalizationResult res = m.Marginalize();
  EXPECT_EQ(res.prior.Rank(), 1);
  EXPECT_LT((res.H * Eigen::Vector2d(1.0, 1.0)).norm(), 1e-10);
  // H* = 100 [[2,-1],[-1,2]] - 100 [[1,1],[1,1]] / 2 = 150 [[1,-1],[-1,1]].
  Eigen::Matrix2d expected;
  expected << 150.0, -150.0, -150.0, 150.0;
  EXPECT_LT(RelativeMaxError(res.prior.J.transpose() * res.prior.J, expected), 1e-12);
}

// ---------------------------------------------------------------- pose graph

struct PosePriorResidual {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p(x);
    const Eigen::Map<const Eigen::Quaternion<T>> q(x + 3);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> res(r);
    res.template head<3>() = T(w_p) * (p - p_m.cast<T>());
    res.template tail<3>() = T(w_q) * LogQ(Eigen::Quaternion<T>(q_m.conjugate().cast<T>() * q));
    return true;
  }
  Eigen::Vector3d p_m;
  Eigen::Quaterniond q_m;
  double w_p, w_q;
};

// T_i⁻¹ T_j against a measured relative pose (p_ij, q_ij).
struct RelativePoseResidual {
  template <typename T>
  bool operator()(const T* xi, const T* xj, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_i(xi), p_j(xj);
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(xi + 3), q_j(xj + 3);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> res(r);
    res.template head<3>() = T(w_p) * (q_i.conjugate() * (p_j - p_i) - p_ij.cast<T>());
    res.template tail<3>() =
        T(w_q) * LogQ(Eigen::Quaternion<T>(q_ij.conjugate().cast<T>() * q_i.conjugate() * q_j));
    return true;
  }
  Eigen::Vector3d p_ij;
  Eigen::Quaterniond q_ij;
  double w_p, w_q;
};

// Five poses, a prior on pose 0, odometry and loop edges, one outlier edge 0-3
// under a Huber loss that ends in its linear region. Poses are 7-dim blocks.
class PoseGraph : public ::testing::Test {
 protected:
  struct Edge {
    int i, j;  // j < 0: prior on i
    std::unique_ptr<ceres::CostFunction> cost;
    bool robust;
  };

  void SetUp() override {
    std::mt19937 rng(31);
    std::normal_distribution<double> n(0.0, 1.0);
    std::vector<Eigen::Vector3d> p_true;
    std::vector<Eigen::Quaterniond> q_true;
    for (int k = 0; k < kPoses; ++k) {
      p_true.emplace_back(1.0 * k, 0.3 * std::sin(k), 0.1 * k);
      q_true.push_back(ExpQ(Eigen::Vector3d(0.1 * k, -0.05 * k, 0.4 * k)));
    }
    const double sp = 0.05, sq = 0.02;
    auto noisy_q = [&](const Eigen::Quaterniond& q) {
      return Eigen::Quaterniond(q * ExpQ(Eigen::Vector3d(sq * n(rng), sq * n(rng), sq * n(rng))));
    };
    auto prior = std::make_unique<ceres::AutoDiffCostFunction<PosePriorResidual, 6, 7>>(
        new PosePriorResidual{p_true[0], q_true[0], 100.0, 100.0});
    edges_.push_back(Edge{0, -1, std::move(prior), false});
    const int pairs[][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {0, 2}, {1, 3}, {2, 4}, {0, 3}};
    for (const auto& pr : pairs) {
      const int i = pr[0], j = pr[1];
      Eigen::Vector3d p_ij = q_true[i].conjugate() * (p_true[j] - p_true[i]);
      p_ij += sp * Eigen::Vector3d(n(rng), n(rng), n(rng));
      const bool outlier = i == 0 && j == 3;
      if (outlier) p_ij += Eigen::Vector3d(1.0, -0.5, 0.3);
      const Eigen::Quaterniond q_ij = noisy_q(q_true[i].conjugate() * q_true[j]);
      auto cost = std::make_unique<ceres::AutoDiffCostFunction<RelativePoseResidual, 6, 7, 7>>(
          new RelativePoseResidual{p_ij, q_ij, 1.0 / sp, 1.0 / sq});
      edges_.push_back(Edge{i, j, std::move(cost), outlier});
    }
    for (int k = 0; k < kPoses; ++k) {
      const Eigen::Vector3d p = p_true[k] + 0.2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      const Eigen::Quaterniond q = ExpQ(Eigen::Vector3d(0.1 * n(rng), 0.1 * n(rng), 0.1 * n(rng))) * q_true[k];
      x_[k] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    }
    // Solve the full problem; its solution is the linearization point.
    ceres::Problem full(NonOwningProblem());
    AddEdges(&full, [](const Edge&) { return true; });
    for (auto& x : x_) full.SetManifold(x.data(), &manifold_);
    ceres::Solver::Summary summary;
    ceres::Solve(TightOptions(), &full, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable());
    x_full_ = x_;
  }

  template <typename Pred>
  void AddEdges(ceres::Problem* problem, Pred use) {
    for (const Edge& e : edges_) {
      if (!use(e)) continue;
      ceres::LossFunction* loss = e.robust ? &huber_ : nullptr;
      if (e.j < 0)
        problem->AddResidualBlock(e.cost.get(), loss, x_[e.i].data());
      else
        problem->AddResidualBlock(e.cost.get(), loss, x_[e.i].data(), x_[e.j].data());
    }
  }

  // Edges touching `removed`, except those already folded into an earlier prior.
  void AddEdgesTo(Marginalizer* m, int removed, int first_alive = 0) {
    for (const Edge& e : edges_) {
      if (e.i != removed && e.j != removed) continue;
      if (e.i < first_alive) continue;
      std::vector<double*> blocks = {x_[e.i].data()};
      if (e.j >= 0) blocks.push_back(x_[e.j].data());
      m->AddResidualBlock(e.cost.get(), e.robust ? &huber_ : nullptr, blocks);
    }
  }

  void DeclarePoses(Marginalizer* m) {
    for (int k = 0; k < kPoses; ++k)
      m->AddParameterBlock(x_[k].data(), BlockChart::Pose(), "pose" + std::to_string(k));
  }

  void Perturb(int from, std::mt19937& rng) {
    for (int k = from; k < kPoses; ++k) {
      const Eigen::VectorXd d = RandomVector(rng, 6, 0.1);
      std::vector<double> out(7);
      ChartPlus(BlockChart::Pose(), x_[k].data(), d, out.data());
      x_[k] = {out[0], out[1], out[2], out[3], out[4], out[5], out[6]};
    }
  }

  // Max position and rotation difference of poses [from, kPoses) to the full solution.
  void ExpectMatchesFull(int from, double tol) {
    for (int k = from; k < kPoses; ++k) {
      const Eigen::VectorXd d = ChartMinus(
          BlockChart::Pose(), x_[k].data(), Eigen::Map<const Eigen::VectorXd>(x_full_[k].data(), 7));
      EXPECT_LT(d.head<3>().norm(), tol) << "pose" << k << " position";
      EXPECT_LT(d.tail<3>().norm(), tol) << "pose" << k << " rotation";
    }
  }

  static constexpr int kPoses = 5;
  std::array<std::array<double, 7>, kPoses> x_{};
  std::array<std::array<double, 7>, kPoses> x_full_{};
  std::vector<Edge> edges_;
  ceres::HuberLoss huber_{0.5};
  PoseManifold manifold_;
};

TEST_F(PoseGraph, HuberEdgeIsInItsLinearRegionAtTheSolution) {
  const Edge& e = edges_.back();
  ASSERT_TRUE(e.robust);
  double* params[2] = {x_[e.i].data(), x_[e.j].data()};
  Eigen::Matrix<double, 6, 1> r;
  ASSERT_TRUE(e.cost->Evaluate(params, r.data(), nullptr));
  EXPECT_GT(r.norm(), 2.0 * 0.5);
}

TEST_F(PoseGraph, ReducedSolveMatchesFullSolve) {
  Marginalizer m;
  DeclarePoses(&m);
  m.MarginalizeBlock(x_[0].data());
  AddEdgesTo(&m, 0);
  const MarginalizationResult res = m.Marginalize();
  ASSERT_EQ(res.prior.blocks.size(), 3u);  // pose1, pose2, pose3
  EXPECT_EQ(res.prior.Rank(), 18);
  EXPECT_EQ(res.marginalized_rank, 6);
  MarginalizationPriorFactor prior(res.prior);

  std::mt19937 rng(32);
  Perturb(1, rng);  // x0 in the prior is a copy: moving the blocks must not move it
  ceres::Problem reduced(NonOwningProblem());
  AddEdges(&reduced, [](const Edge& e) { return e.i != 0 && e.j != 0; });
  reduced.AddResidualBlock(&prior, nullptr, res.prior.blocks);
  for (int k = 1; k < kPoses; ++k) reduced.SetManifold(x_[k].data(), &manifold_);
  ceres::Solver::Summary summary;
  ceres::Solve(TightOptions(), &reduced, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  // The full solution is a stationary point of the reduced problem (b_m = 0 there);
  // the tolerance covers the two solvers' convergence.
  ExpectMatchesFull(1, 1e-7);
}

TEST_F(PoseGraph, TwoSuccessiveMarginalizationsMatchFullSolve) {
  Marginalizer m1;
  DeclarePoses(&m1);
  m1.MarginalizeBlock(x_[0].data());
  AddEdgesTo(&m1, 0);
  const MarginalizationResult res1 = m1.Marginalize();
  auto prior1 = std::make_shared<MarginalizationPriorFactor>(res1.prior);

  // Next slide: remove pose1; the first prior is one of the residuals touching it.
  Marginalizer m2;
  DeclarePoses(&m2);
  m2.MarginalizeBlock(x_[1].data());
  AddEdgesTo(&m2, 1, /*first_alive=*/1);
  m2.AddResidualBlock(prior1, nullptr, res1.prior.blocks);
  const MarginalizationResult res2 = m2.Marginalize();
  ASSERT_EQ(res2.prior.blocks.size(), 2u);  // pose2, pose3 (pose4 is not linked to pose1)
  EXPECT_EQ(res2.prior.blocks[0], x_[2].data());
  MarginalizationPriorFactor prior2(res2.prior);

  std::mt19937 rng(33);
  Perturb(2, rng);
  ceres::Problem reduced(NonOwningProblem());
  AddEdges(&reduced, [](const Edge& e) { return e.i >= 2 && e.j >= 2; });
  reduced.AddResidualBlock(&prior2, nullptr, res2.prior.blocks);
  for (int k = 2; k < kPoses; ++k) reduced.SetManifold(x_[k].data(), &manifold_);
  ceres::Solver::Summary summary;
  ceres::Solve(TightOptions(), &reduced, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  ExpectMatchesFull(2, 1e-7);
}

TEST_F(PoseGraph, PriorJacobiansMatchNumericAwayFromX0) {
  Marginalizer m;
  DeclarePoses(&m);
  m.MarginalizeBlock(x_[0].data());
  AddEdgesTo(&m, 0);
  const MarginalizationResult res = m.Marginalize();
  const MarginalizationPriorFactor prior(res.prior);
  const std::vector<const ceres::Manifold*> manifolds(3, &manifold_);
  std::mt19937 rng(34);
  for (int trial = 0; trial < 20; ++trial) {
    Perturb(1, rng);
    // |J_prior| ~ 1e2 here (sigmas 0.02-0.05), so the same relative tolerance as above.
    EXPECT_TRUE(CheckAgainstNumeric(prior, res.prior.blocks, manifolds, 1e-6, 1e-7));
  }
}

// ---------------------------------------------------------------- structured fast path

// A sliding-window-shaped problem with affine residuals in the ambient
// parameters: poses (Pose chart), speed_bias (9), one extrinsic (Pose) and
// features (Euclidean(feature_dim), inverse depths for 1) anchored in frame 0.
// Residuals as in the estimator: an IMU-like 15-dim residual (pose0, sb0,
// pose1, sb1), 2-dim reprojection-like residuals (pose0, pose_j, ex, feature)
// under Huber(1) (some in its linear region), and optionally a previous prior
// over every pose, sb0 and the extrinsic. Options create rank deficiencies.
struct WindowConfig {
  int frames = 6;
  int features = 12;
  int feature_dim = 1;
  bool prior = true;
  bool translation_gauge = false;  // residuals see pose positions only as differences
  int uninformed_feature = -1;     // its residuals do not depend on it (D_i = 0)
  int weak_feature = -1;           // its Jacobian scaled by 1e-9 (below the threshold)
  bool unobserved_gyro_bias = false;  // sb0's last 3 columns never appear
};

struct WindowProblem {
  struct Residual {
    std::shared_ptr<LinearCost> cost;
    bool robust;
    std::vector<double*> blocks;
  };
  std::vector<std::vector<double>> pose, sb, feature;
  std::vector<double> ex;
  std::vector<Residual> residuals;
  std::vector<std::pair<double*, BlockChart>> declared;  // declaration order
  std::vector<double*> marginalized;
  ceres::HuberLoss huber{1.0};

  WindowProblem(const WindowConfig& cfg, std::mt19937& rng) {
    auto random_pose = [&] {
      const Eigen::Quaterniond q = RandomRotation(rng, 2.0);
      const Eigen::VectorXd p = RandomVector(rng, 3, 1.0);
      return std::vector<double>{p[0], p[1], p[2], q.x(), q.y(), q.z(), q.w()};
    };
    for (int k = 0; k < cfg.frames; ++k) {
      pose.push_back(random_pose());
      const Eigen::VectorXd v = RandomVector(rng, 9, 0.3);
      sb.emplace_back(v.data(), v.data() + 9);
    }
    ex = random_pose();
    for (int f = 0; f < cfg.features; ++f) {
      const Eigen::VectorXd v = RandomVector(rng, cfg.feature_dim, 0.5).array() + 1.0;
      feature.emplace_back(v.data(), v.data() + v.size());
    }
    // Declared interleaved (as the estimator does on first use), not grouped.
    for (int k = 0; k < cfg.frames; ++k) {
      declared.push_back({pose[k].data(), BlockChart::Pose()});
      declared.push_back({sb[k].data(), BlockChart::Euclidean(9)});
      if (k == 0) declared.push_back({ex.data(), BlockChart::Pose()});
      for (int f = k; f < cfg.features; f += cfg.frames)
        declared.push_back({feature[f].data(), BlockChart::Euclidean(cfg.feature_dim)});
    }
    marginalized = {pose[0].data(), sb[0].data()};
    for (auto& f : feature) marginalized.push_back(f.data());

    // Residual r = A x - z with z set so that r at the current x is `target`.
    auto add = [&](std::vector<double*> blocks, std::vector<Eigen::MatrixXd> A,
                   const Eigen::VectorXd& target, bool robust) {
      if (cfg.translation_gauge) {  // position columns of the poses sum to zero
        std::vector<int> poses;
        for (size_t i = 0; i < blocks.size(); ++i)
          for (auto& p : pose)
            if (blocks[i] == p.data()) poses.push_back(static_cast<int>(i));
        Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(A[0].rows(), 3);
        for (size_t i = 1; i < poses.size(); ++i) sum += A[poses[i]].leftCols(3);
        A[poses[0]].leftCols(3) = -sum;
      }
      Eigen::VectorXd z = -target;
      for (size_t i = 0; i < blocks.size(); ++i)
        z += A[i] * Eigen::Map<const Eigen::VectorXd>(blocks[i], A[i].cols());
      residuals.push_back({std::make_shared<LinearCost>(A, z), robust, blocks});
    };
    {
      Eigen::MatrixXd A_sb0 = RandomMatrix(rng, 15, 9, 30.0);
      if (cfg.unobserved_gyro_bias) A_sb0.rightCols(3).setZero();
      add({pose[0].data(), sb[0].data(), pose[1].data(), sb[1].data()},
          {RandomMatrix(rng, 15, 7, 30.0), A_sb0, RandomMatrix(rng, 15, 7, 30.0),
           RandomMatrix(rng, 15, 9, 30.0)},
          RandomVector(rng, 15, 1.0), false);
    }
    std::uniform_int_distribution<int> track(1, cfg.frames - 1);
    for (int f = 0; f < cfg.features; ++f) {
      // An inverse depth (feature 0) may be seen only once more; a 3-D point
      // needs two more views (4 rows) to be determined.
      const int last = cfg.feature_dim == 1 ? (f == 0 ? 1 : track(rng)) : std::max(2, track(rng));
      for (int k = 1; k <= last; ++k) {
        Eigen::MatrixXd A_f = RandomMatrix(rng, 2, cfg.feature_dim, 300.0);
        if (f == cfg.uninformed_feature) A_f.setZero();
        if (f == cfg.weak_feature) A_f *= 1e-9;
        // Every fourth residual lands in Huber's linear region.
        const double scale = (f + k) % 4 == 0 ? 3.0 : 0.5;
        add({pose[0].data(), pose[k].data(), ex.data(), feature[f].data()},
            {RandomMatrix(rng, 2, 7, 300.0), RandomMatrix(rng, 2, 7, 300.0),
             RandomMatrix(rng, 2, 7, 30.0), A_f},
            RandomVector(rng, 2, scale), true);
      }
    }
    if (cfg.prior) {
      std::vector<double*> blocks;
      std::vector<Eigen::MatrixXd> A;
      const int rows = 6 * cfg.frames + 9 + 6;
      for (auto& p : pose) {
        blocks.push_back(p.data());
        A.push_back(RandomMatrix(rng, rows, 7, 10.0));
      }
      blocks.push_back(sb[0].data());
      A.push_back(RandomMatrix(rng, rows, 9, 10.0));
      if (cfg.unobserved_gyro_bias) A.back().rightCols(3).setZero();
      blocks.push_back(ex.data());
      A.push_back(RandomMatrix(rng, rows, 7, 10.0));
      add(blocks, A, RandomVector(rng, rows, 1.0), false);
    }
  }

  MarginalizationResult Run(bool exploit_structure) const {
    MarginalizationOptions options;
    options.exploit_structure = exploit_structure;
    Marginalizer m(options);
    for (const auto& [values, chart] : declared) m.AddParameterBlock(values, chart);
    for (double* b : marginalized) m.MarginalizeBlock(b);
    for (const Residual& r : residuals)
      m.AddResidualBlock(r.cost, r.robust ? std::shared_ptr<const ceres::LossFunction>(
                                                &huber, [](const void*) {})
                                          : nullptr,
                         r.blocks);
    return m.Marginalize();
  }
};

// Dense reference, written independently of Marginalizer: tangent Jacobians
// assembled into one H (marginalized blocks first), the loss as a per-residual
// weight (Huber has rho'' <= 0: weight rho'), and H_mm⁺ from an SVD with the
// documented threshold.
struct DenseReference {
  Eigen::MatrixXd H_star;
  Eigen::VectorXd b_star;
  int marginalized_rank = 0;
  int prior_rank = 0;
};

int ThresholdedRank(const Eigen::VectorXd& sigma_descending) {
  const double floor = std::max(1e-8, 1e-12 * sigma_descending[0]);
  return static_cast<int>((sigma_descending.array() > floor).count());
}

DenseReference ComputeReference(const WindowProblem& p) {
  // Touched blocks only: marginalized, then kept, each in declaration order.
  std::vector<double*> order;
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& declared : p.declared) {
      double* const values = declared.first;  // a named copy: lambdas cannot capture bindings
      const bool m = std::find(p.marginalized.begin(), p.marginalized.end(), values) !=
                     p.marginalized.end();
      const bool touched = std::any_of(p.residuals.begin(), p.residuals.end(), [&](const auto& r) {
        return std::find(r.blocks.begin(), r.blocks.end(), values) != r.blocks.end();
      });
      if (touched && m == (pass == 0)) order.push_back(values);
    }
  std::vector<int> offset;
  std::vector<BlockChart> charts;
  int n = 0, n_marg = 0;
  for (double* b : order) {
    const auto it = std::find_if(p.declared.begin(), p.declared.end(),
                                 [&](const auto& d) { return d.first == b; });
    offset.push_back(n);
    charts.push_back(it->second);
    n += it->second.TangentSize();
    if (std::find(p.marginalized.begin(), p.marginalized.end(), b) != p.marginalized.end())
      n_marg = n;
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (const auto& res : p.residuals) {
    const int m = static_cast<int>(res.cost->z().size());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
    Eigen::VectorXd r = -res.cost->z();
    for (size_t i = 0; i < res.blocks.size(); ++i) {
      const int k = static_cast<int>(std::find(order.begin(), order.end(), res.blocks[i]) -
                                     order.begin());
      const Eigen::MatrixXd& A = res.cost->A()[i];
      r += A * Eigen::Map<const Eigen::VectorXd>(res.blocks[i], A.cols());
      if (charts[k].kind == BlockChart::Kind::kPose) {
        const double* x = res.blocks[i];
        J.middleCols(offset[k], 3) = A.leftCols(3);
        J.middleCols(offset[k] + 3, 3) =
            A.rightCols(4) * RightPlusJacobian(Eigen::Quaterniond(x[6], x[3], x[4], x[5]));
      } else {
        J.middleCols(offset[k], A.cols()) = A;
      }
    }
    double w = 1.0;
    if (res.robust) {
      double rho[3];
      p.huber.Evaluate(r.squaredNorm(), rho);
      w = rho[1];
    }
    H += w * J.transpose() * J;
    b += w * J.transpose() * r;
  }
  const int n_keep = n - n_marg;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(H.topLeftCorner(n_marg, n_marg),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  DenseReference ref;
  ref.marginalized_rank = ThresholdedRank(svd.singularValues());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(n_marg);
  for (int i = 0; i < ref.marginalized_rank; ++i) inv[i] = 1.0 / svd.singularValues()[i];
  const Eigen::MatrixXd H_mm_pinv = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
  const Eigen::MatrixXd H_km = H.bottomLeftCorner(n_keep, n_marg);
  ref.H_star = H.bottomRightCorner(n_keep, n_keep) - H_km * H_mm_pinv * H_km.transpose();
  ref.b_star = b.tail(n_keep) - H_km * H_mm_pinv * b.head(n_marg);
  ref.prior_rank = ThresholdedRank(Eigen::JacobiSVD<Eigen::MatrixXd>(ref.H_star).singularValues());
  return ref;
}

// Max relative differences of one result to the reference; fails the test on
// a rank mismatch.
struct Differences {
  double H = 0, b = 0, prior_info = 0, prior_gradient = 0;
  void Max(const Differences& o) {
    H = std::max(H, o.H);
    b = std::max(b, o.b);
    prior_info = std::max(prior_info, o.prior_info);
    prior_gradient = std::max(prior_gradient, o.prior_gradient);
  }
};

Differences Compare(const MarginalizationResult& res, const DenseReference& ref) {
  EXPECT_EQ(res.marginalized_rank, ref.marginalized_rank);
  EXPECT_EQ(res.prior.Rank(), ref.prior_rank);
  Differences d;
  if (res.H.rows() != ref.H_star.rows()) {
    ADD_FAILURE() << "kept dimension " << res.H.rows() << " vs " << ref.H_star.rows();
    return d;
  }
  d.H = RelativeMaxError(res.H, ref.H_star);
  d.b = RelativeMaxError(res.b, ref.b_star);
  // J_prior is only defined up to a rotation of its rows: compare JᵀJ and Jᵀr.
  d.prior_info = RelativeMaxError(res.prior.J.transpose() * res.prior.J, ref.H_star);
  d.prior_gradient = RelativeMaxError(res.prior.J.transpose() * res.prior.r, ref.b_star);
  return d;
}

// Runs both paths on `trials` random problems of `cfg`; checks them against
// the reference to 1e-9 relative and that the fast path was (not) taken.
Differences CheckBothPaths(const WindowConfig& cfg, int trials, unsigned seed,
                           bool expect_block_elimination) {
  std::mt19937 rng(seed);
  Differences worst;
  for (int trial = 0; trial < trials; ++trial) {
    const WindowProblem p(cfg, rng);
    const DenseReference ref = ComputeReference(p);
    const MarginalizationResult fast = p.Run(true);
    const MarginalizationResult dense = p.Run(false);
    EXPECT_EQ(fast.block_elimination, expect_block_elimination) << "trial " << trial;
    EXPECT_FALSE(dense.block_elimination);
    for (const MarginalizationResult* res : {&fast, &dense}) {
      const Differences d = Compare(*res, ref);
      EXPECT_LT(d.H, 1e-9) << "trial " << trial;
      EXPECT_LT(d.b, 1e-9) << "trial " << trial;
      EXPECT_LT(d.prior_info, 1e-9) << "trial " << trial;
      EXPECT_LT(d.prior_gradient, 1e-9) << "trial " << trial;
      if (res == &fast) worst.Max(d);
    }
  }
  std::printf("[ measured ] exploit_structure vs dense SVD reference, max relative: H* %.1e, b* %.1e, "
              "J'J %.1e, J'r %.1e\n",
              worst.H, worst.b, worst.prior_info, worst.prior_gradient);
  return worst;
}

TEST(MarginalizationStructured, InverseDepthWindowMatchesDenseReference) {
  CheckBothPaths(WindowConfig{}, 10, 41, /*expect_block_elimination=*/true);
}

TEST(MarginalizationStructured, ThreeDimensionalFeatureBlocksMatchDenseReference) {
  WindowConfig cfg;
  cfg.feature_dim = 3;  // independent blocks larger than 1: per-block Cholesky
  CheckBothPaths(cfg, 5, 42, true);
}

TEST(MarginalizationStructured, OnlyIndependentBlocksMarginalized) {
  // The feature blocks alone: H_mm is block diagonal, no dense remainder.
  std::mt19937 rng(43);
  for (int trial = 0; trial < 3; ++trial) {
    WindowProblem p(WindowConfig{}, rng);
    p.marginalized.erase(p.marginalized.begin(), p.marginalized.begin() + 2);
    p.residuals.erase(p.residuals.begin());  // the IMU residual touches no feature
    p.residuals.pop_back();                  // nor does the prior
    const DenseReference ref = ComputeReference(p);
    const MarginalizationResult fast = p.Run(true);
    EXPECT_TRUE(fast.block_elimination);
    const Differences d = Compare(fast, ref);
    EXPECT_LT(std::max({d.H, d.b, d.prior_info, d.prior_gradient}), 1e-9);
  }
}

TEST(MarginalizationStructured, UninformedInverseDepthIsDroppedExactly) {
  WindowConfig cfg;
  cfg.uninformed_feature = 3;  // D_3 = 0: rank of H_mm is one short
  CheckBothPaths(cfg, 5, 44, true);
  std::mt19937 rng(45);
  const WindowProblem p(cfg, rng);
  const MarginalizationResult res = p.Run(true);
  EXPECT_EQ(res.marginalized_rank, res.marginalized_dim - 1);
}

TEST(MarginalizationStructured, TranslationGaugeLeavesRankDeficientPrior) {
  WindowConfig cfg;
  cfg.prior = false;
  cfg.translation_gauge = true;  // common translation of all poses is unobservable
  CheckBothPaths(cfg, 5, 46, true);
  std::mt19937 rng(47);
  const WindowProblem p(cfg, rng);
  const MarginalizationResult res = p.Run(true);
  EXPECT_LE(res.prior.Rank(), res.H.rows() - 3);
  // Moving every kept pose by the same translation changes nothing.
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::VectorXd g = Eigen::VectorXd::Zero(res.H.rows());
    for (size_t i = 0, off = 0; i < res.prior.blocks.size(); ++i) {
      const bool is_pose = std::any_of(p.pose.begin(), p.pose.end(), [&](const auto& x) {
        return x.data() == res.prior.blocks[i];
      });
      if (is_pose) g[off + axis] = 1.0;
      off += res.prior.charts[i].TangentSize();
    }
    EXPECT_LT((res.prior.J * g).norm(), 1e-9 * res.prior.J.norm()) << "axis " << axis;
    EXPECT_LT((res.H * g).norm(), 1e-9 * res.H.norm()) << "axis " << axis;
  }
}

TEST(MarginalizationStructured, NearSingularHmmFallsBackToDensePath) {
  WindowConfig weak;
  weak.weak_feature = 2;  // an eigenvalue of H_mm below the floor, but not zero
  CheckBothPaths(weak, 5, 48, /*expect_block_elimination=*/false);
  WindowConfig bias;
  bias.unobserved_gyro_bias = true;  // three zero eigenvalues in the dense remainder
  CheckBothPaths(bias, 5, 49, false);
  std::mt19937 rng(50);
  const WindowProblem p(bias, rng);
  EXPECT_EQ(p.Run(true).marginalized_rank, p.Run(true).marginalized_dim - 3);
}

// ---------------------------------------------------------------- robust losses

// xk (kept) and xm (removed), both 1-D: r_a = 2 xm (no loss) and
// r_b = a xk + c xm - z under `loss`. With J_b = [a c] and weights
// h (for the Hessian) and g (for the gradient) the hand-computed prior is
//   H* = h a² - (h a c)² / (4 + h c²),  b* = g a r_b - h a c (4 xm + g c r_b) / (4 + h c²).
struct TwoScalarProblem {
  double xk = 2.0, xm = -0.4;
  const double a = 1.5, c = -0.7, z = 0.3;
  double rb() const { return a * xk + c * xm - z; }

  MarginalizationResult Run(const ceres::LossFunction* loss) {
    Marginalizer m;
    m.AddParameterBlock(&xk, BlockChart::Euclidean(1), "xk");
    m.AddParameterBlock(&xm, BlockChart::Euclidean(1), "xm");
    m.MarginalizeBlock(&xm);
    m.AddResidualBlock(std::make_shared<LinearCost>(
                           std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Constant(1, 1, 2.0)},
                           Eigen::VectorXd::Zero(1)),
                       nullptr, {&xm});
    m.AddResidualBlock(std::make_shared<LinearCost>(
                           std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Constant(1, 1, a),
                                                        Eigen::MatrixXd::Constant(1, 1, c)},
                           Eigen::VectorXd::Constant(1, z)),
                       std::shared_ptr<const ceres::LossFunction>(loss, [](const void*) {}),
                       {&xk, &xm});
    return m.Marginalize();
  }
  void Expect(const MarginalizationResult& res, double h, double g) const {
    const double H = h * a * a - (h * a * c) * (h * a * c) / (4.0 + h * c * c);
    const double b = g * a * rb() - h * a * c * (4.0 * xm + g * c * rb()) / (4.0 + h * c * c);
    ASSERT_EQ(res.H.rows(), 1);
    EXPECT_NEAR(res.H(0, 0), H, 1e-12 * std::abs(H));
    EXPECT_NEAR(res.b(0), b, 1e-12 * std::abs(b));
    EXPECT_NEAR((res.prior.J.transpose() * res.prior.J)(0, 0), H, 1e-12 * std::abs(H));
    EXPECT_NEAR((res.prior.J.transpose() * res.prior.r)(0), b, 1e-12 * std::abs(b));
  }
};

TEST(MarginalizationRobust, HuberInLinearRegionScalesBySqrtRhoPrime) {
  TwoScalarProblem p;
  const double delta = 0.5;
  ASSERT_GT(std::abs(p.rb()), delta);
  const ceres::HuberLoss huber(delta);
  // rho(s) = 2 delta sqrt(s) - delta², rho' = delta / |r|, rho'' < 0: no curvature term.
  const double rho1 = delta / std::abs(p.rb());
  p.Expect(p.Run(&huber), rho1, rho1);
}

TEST(MarginalizationRobust, HuberInQuadraticRegionIsPlainLeastSquares) {
  TwoScalarProblem p;
  const ceres::HuberLoss huber(10.0);
  p.Expect(p.Run(&huber), 1.0, 1.0);
  p.Expect(p.Run(nullptr), 1.0, 1.0);
}

// rho(s) = s + k s²: rho'' > 0, so the Triggs correction applies and
// J̃ᵀJ̃ = (rho' + 2 rho'' r²) JᵀJ for a scalar residual; the gradient stays rho' Jᵀ r.
class QuadraticPlusLoss final : public ceres::LossFunction {
 public:
  explicit QuadraticPlusLoss(double k) : k_(k) {}
  void Evaluate(double s, double rho[3]) const override {
    rho[0] = s + k_ * s * s;
    rho[1] = 1.0 + 2.0 * k_ * s;
    rho[2] = 2.0 * k_;
  }

 private:
  double k_;
};

TEST(MarginalizationRobust, PositiveCurvatureGetsTheRankOneCorrection) {
  TwoScalarProblem p;
  const double k = 0.3;
  const QuadraticPlusLoss loss(k);
  const double s = p.rb() * p.rb();
  const double rho1 = 1.0 + 2.0 * k * s, rho2 = 2.0 * k;
  p.Expect(p.Run(&loss), rho1 + 2.0 * rho2 * s, rho1);
}

// ---------------------------------------------------------------- bad input

class BadCost final : public ceres::SizedCostFunction<1, 2> {
 public:
  enum class Mode { kNanResidual, kNanJacobian, kFails };
  explicit BadCost(Mode mode) : mode_(mode) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    r[0] = mode_ == Mode::kNanResidual ? std::nan("") : x[0][0];
    if (J != nullptr && J[0] != nullptr) {
      J[0][0] = mode_ == Mode::kNanJacobian ? std::nan("") : 1.0;
      J[0][1] = 0.0;
    }
    return mode_ != Mode::kFails;
  }

 private:
  Mode mode_;
};

// Runs `f`, expects std::invalid_argument whose message contains every string in `parts`.
template <typename F>
void ExpectInvalid(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const auto& part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "message '" << e.what() << "' lacks '" << part << "'";
  }
}

TEST(MarginalizationBadInput, UndeclaredBlock) {
  double a[2] = {0, 0}, b[2] = {0, 0};
  Marginalizer m;
  m.AddParameterBlock(a, BlockChart::Euclidean(2), "a");
  const BadCost cost(BadCost::Mode::kFails);
  ExpectInvalid([&] { m.AddResidualBlock(&cost, nullptr, {b}); }, {"block@", "not declared"});
  ExpectInvalid([&] { m.MarginalizeBlock(b); }, {"block@", "not declared"});
}

TEST(MarginalizationBadInput, BlockSizeDoesNotMatchChart) {
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};
  Marginalizer m;
  m.AddParameterBlock(pose, BlockChart::Pose(), "pose_a");
  const BadCost cost(BadCost::Mode::kFails);  // declares a 2-dim block
  ExpectInvalid([&] { m.AddResidualBlock(&cost, nullptr, {pose}); },
                {"'pose_a'", "size 2", "Pose(7)"});
  ExpectInvalid([&] { m.AddParameterBlock(pose, BlockChart::Euclidean(7), "pose_a"); },
                {"'pose_a'", "Pose(7)", "Euclidean(7)"});
  double q[4] = {0, 0, 0, 1};
  ExpectInvalid([&] { m.AddParameterBlock(q, BlockChart{BlockChart::Kind::kQuaternion, 3}, "q"); },
                {"'q'"});
}

TEST(MarginalizationBadInput, NothingToMarginalize) {
  double a[2] = {0, 0}, b[2] = {0, 0};
  const BadCost cost(BadCost::Mode::kFails);
  {
    Marginalizer m;
    m.AddParameterBlock(a, BlockChart::Euclidean(2), "a");
    m.AddResidualBlock(&cost, nullptr, {a});
    ExpectInvalid([&] { m.Marginalize(); }, {"nothing to marginalize"});
  }
  {
    Marginalizer m;
    m.AddParameterBlock(a, BlockChart::Euclidean(2), "a");
    m.AddParameterBlock(b, BlockChart::Euclidean(2), "b_removed");
    m.MarginalizeBlock(b);
    m.AddResidualBlock(&cost, nullptr, {a});
    ExpectInvalid([&] { m.Marginalize(); }, {"nothing to marginalize", "'b_removed'"});
  }
}

TEST(MarginalizationBadInput, NonFiniteOrFailedEvaluation) {
  double a[2] = {1, 2};
  const std::vector<std::pair<BadCost::Mode, std::string>> cases = {
      {BadCost::Mode::kNanResidual, "non-finite residual"},
      {BadCost::Mode::kNanJacobian, "non-finite Jacobian for block 'feature7'"},
      {BadCost::Mode::kFails, "returned false"}};
  for (const auto& [mode, text] : cases) {
    const BadCost cost(mode);
    Marginalizer m;
    m.AddParameterBlock(a, BlockChart::Euclidean(2), "feature7");
    m.MarginalizeBlock(a);
    m.AddResidualBlock(&cost, nullptr, {a});
    ExpectInvalid([&] { m.Marginalize(); }, {text, "'feature7'"});
  }
  a[1] = std::nan("");
  const BadCost cost(BadCost::Mode::kNanJacobian);
  Marginalizer m;
  m.AddParameterBlock(a, BlockChart::Euclidean(2), "feature7");
  m.MarginalizeBlock(a);
  m.AddResidualBlock(&cost, nullptr, {a});
  ExpectInvalid([&] { m.Marginalize(); }, {"'feature7'", "non-finite values"});
}

}  // namespace
}  // namespace mdevio
