// Marginalization of parameter blocks out of a sliding window: the routine
// that turns the residual blocks touching the blocks to be removed into a
// linearized prior on the blocks they share with the rest of the window
// (see docs/marginalization.md for the whole story).
//
//   mdevio::Marginalizer marg;
//   marg.AddParameterBlock(pose0, BlockChart::Pose(), "pose0");
//   marg.AddParameterBlock(sb0, BlockChart::Euclidean(9), "speed_bias0");
//   ...                                  // every block the residuals below touch
//   marg.MarginalizeBlock(pose0);
//   marg.MarginalizeBlock(sb0);
//   marg.AddResidualBlock(imu_01, nullptr, {pose0, sb0, pose1, sb1});
//   marg.AddResidualBlock(reproj, huber, {pose0, pose3, ex, lambda7});
//   mdevio::MarginalizationResult res = marg.Marginalize();   // linearizes here
//   problem.AddResidualBlock(new MarginalizationPriorFactor(res.prior), nullptr,
//                            res.prior.blocks);
//
// What Marginalize() does, at the current values of every block (the
// linearization point):
//  1. evaluates each residual block and its ambient Jacobians, and maps them to
//     the project's tangent chart (right perturbation, so3.h):
//     J_tangent = J_ambient · RightPlusJacobian(q) for quaternion parts;
//  2. applies the robust loss as Ceres' Corrector does, so the prior carries
//     the Gauss-Newton Hessian the solver itself used: with s = |r|² and
//     rho' = rho'(s), rho'' = rho''(s), if s == 0 or rho'' <= 0 (every robust
//     loss outside its quadratic region): J̃ = sqrt(rho') J, r̃ = sqrt(rho') r;
//     otherwise the Triggs correction, alpha = 1 - sqrt(1 + 2 s rho''/rho'),
//     J̃ = sqrt(rho') (I - alpha r rᵀ/s) J, r̃ = sqrt(rho') r / (1 - alpha),
//     which gives J̃ᵀJ̃ = rho' JᵀJ + 2 rho'' Jᵀ r rᵀ J. In both cases
//     J̃ᵀ r̃ = rho' Jᵀ r, the exact gradient of ½ rho(s);
//  3. accumulates H = Σ J̃ᵀJ̃ and b = Σ J̃ᵀ r̃, marginalized blocks first;
//  4. takes the Schur complement H* = H_kk - H_km H_mm⁺ H_mk,
//     b* = b_k - H_km H_mm⁺ b_m, where H_mm⁺ is the pseudo-inverse from a
//     symmetric eigendecomposition (eigenvalue threshold below);
//  5. factors H* = V Λ Vᵀ and keeps the eigenvalues above the threshold:
//     J_prior = Λ^½ Vᵀ, r_prior = Λ^-½ Vᵀ b*, so that
//     ½|r_prior + J_prior δ|² = ½ δᵀ H* δ + b*ᵀ δ + const.
// The eigenvalue threshold (both decompositions) keeps λ iff
//   λ > max(absolute_eigenvalue_floor, relative_eigenvalue_floor · λ_max);
// smaller and negative eigenvalues (round-off, unobservable directions such as
// global position and yaw) are dropped, so J_prior has rank rows.
//
// Ownership: the raw-pointer AddResidualBlock does not take ownership; the cost
// and loss functions (typically owned by the ceres::Problem) must outlive the
// call to Marginalize(). The shared_ptr overload shares ownership instead.
// Blocks must be declared (AddParameterBlock) before a residual uses them.
// Residuals that touch no marginalized block are allowed and are folded into
// the prior. Parameter values are read only inside Marginalize(); the result
// holds copies (x0), never pointers into changing memory except `blocks`, the
// addresses to re-add the prior with.
//
// Not thread-safe: one Marginalizer per thread.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include "mdevio/factors/marginalization_prior_factor.h"
#include "mdevio/factors/so3.h"

namespace mdevio {

struct MarginalizationOptions {
  // Eigenvalues λ of H_mm and of the Schur complement count iff
  // λ > max(absolute_eigenvalue_floor, relative_eigenvalue_floor · λ_max).
  // The absolute floor is VINS-Mono's 1e-8; the relative one sits a few
  // orders above double round-off of an n x n eigendecomposition.
  double absolute_eigenvalue_floor = 1e-8;
  double relative_eigenvalue_floor = 1e-12;
};

struct MarginalizationResult {
  LinearizedPrior prior;         // feed to MarginalizationPriorFactor
  Eigen::MatrixXd H;             // Schur complement H* in the kept tangent chart
  Eigen::VectorXd b;             // b*, same chart (gradient convention)
  int marginalized_dim = 0;      // tangent size of the removed blocks
  int marginalized_rank = 0;     // eigenvalues of H_mm kept in its pseudo-inverse
};

class Marginalizer {
 public:
  explicit Marginalizer(MarginalizationOptions options = {}) : options_(options) {}

  // Declares a block and its chart. `name` appears in error messages.
  void AddParameterBlock(double* values, BlockChart chart, std::string name = {}) {
    if (values == nullptr)
      throw std::invalid_argument("Marginalizer::AddParameterBlock: null block '" + name + "'");
    if (name.empty()) name = AddressName(values);
    if (chart.ambient_size <= 0 ||
        (chart.kind == BlockChart::Kind::kPose && chart.ambient_size != 7) ||
        (chart.kind == BlockChart::Kind::kQuaternion && chart.ambient_size != 4))
      throw std::invalid_argument("Marginalizer::AddParameterBlock: block '" + name +
                                  "' has invalid chart " + chart.Describe());
    const auto it = index_.find(values);
    if (it != index_.end()) {
      const BlockInfo& old = blocks_[it->second];
      if (old.chart.kind != chart.kind || old.chart.ambient_size != chart.ambient_size)
        throw std::invalid_argument("Marginalizer::AddParameterBlock: block '" + name +
                                    "' was declared before as " + old.chart.Describe() +
                                    " and now as " + chart.Describe());
      return;
    }
    index_.emplace(values, static_cast<int>(blocks_.size()));
    blocks_.push_back(BlockInfo{values, chart, std::move(name), false});
  }

  // Marks a declared block for removal.
  void MarginalizeBlock(const double* values) {
    const auto it = index_.find(values);
    if (it == index_.end())
      throw std::invalid_argument("Marginalizer::MarginalizeBlock: block " +
                                  AddressName(values) + " was not declared");
    blocks_[it->second].marginalize = true;
  }

  // Non-owning: `cost` and `loss` (may be null) must outlive Marginalize().
  void AddResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                        std::vector<double*> block_values) {
    AddResidualBlock(std::shared_ptr<const ceres::CostFunction>(cost, [](const void*) {}),
                     std::shared_ptr<const ceres::LossFunction>(loss, [](const void*) {}),
                     std::move(block_values));
  }

  // Shares ownership of `cost` and `loss` (may be null).
  void AddResidualBlock(std::shared_ptr<const ceres::CostFunction> cost,
                        std::shared_ptr<const ceres::LossFunction> loss,
                        std::vector<double*> block_values) {
    auto where = [this] {
      return "Marginalizer::AddResidualBlock (residual " + std::to_string(residuals_.size()) +
             "): ";
    };
    if (!cost) throw std::invalid_argument(where() + "null cost function");
    const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
    if (sizes.size() != block_values.size())
      throw std::invalid_argument(where() + "the cost function has " +
                                  std::to_string(sizes.size()) + " parameter blocks but " +
                                  std::to_string(block_values.size()) + " were given");
    if (cost->num_residuals() <= 0)
      throw std::invalid_argument(where() + "the cost function has no residuals");
    ResidualInfo res;
    for (size_t i = 0; i < block_values.size(); ++i) {
      const auto it = index_.find(block_values[i]);
      if (it == index_.end())
        throw std::invalid_argument(where() + "parameter block " + std::to_string(i) + " (" +
                                    AddressName(block_values[i]) +
                                    ") was not declared with AddParameterBlock");
      const BlockInfo& info = blocks_[it->second];
      if (sizes[i] != info.chart.AmbientSize())
        throw std::invalid_argument(where() + "parameter block " + std::to_string(i) + " '" +
                                    info.name + "' has size " + std::to_string(sizes[i]) +
                                    " in the cost function but its chart is " +
                                    info.chart.Describe());
      for (int prev : res.blocks)
        if (prev == it->second)
          throw std::invalid_argument(where() + "block '" + info.name + "' is passed twice");
      res.blocks.push_back(it->second);
    }
    res.cost = std::move(cost);
    res.loss = std::move(loss);
    residuals_.push_back(std::move(res));
  }

  // Linearizes at the current block values and returns the prior (see header).
  MarginalizationResult Marginalize() const {
    // Touched blocks only; marginalized ones first, each group in declaration order.
    std::vector<bool> touched(blocks_.size(), false);
    bool touches_marginalized = false;
    for (const ResidualInfo& res : residuals_)
      for (int bi : res.blocks) {
        touched[bi] = true;
        touches_marginalized = touches_marginalized || blocks_[bi].marginalize;
      }
    if (!touches_marginalized) {
      std::string marked;
      for (const BlockInfo& b : blocks_)
        if (b.marginalize) marked += (marked.empty() ? "'" : ", '") + b.name + "'";
      throw std::invalid_argument(
          marked.empty()
              ? "Marginalizer::Marginalize: nothing to marginalize (no block was marked with "
                "MarginalizeBlock)"
              : "Marginalizer::Marginalize: nothing to marginalize (no residual block touches "
                "the marked blocks " + marked + ")");
    }
    std::vector<int> order;
    for (int pass = 0; pass < 2; ++pass)
      for (size_t i = 0; i < blocks_.size(); ++i)
        if (touched[i] && blocks_[i].marginalize == (pass == 0))
          order.push_back(static_cast<int>(i));
    std::vector<int> offset(blocks_.size(), -1);
    int n = 0, n_marg = 0;
    for (int bi : order) {
      offset[bi] = n;
      n += blocks_[bi].chart.TangentSize();
      if (blocks_[bi].marginalize) n_marg = n;
    }
    for (int bi : order) CheckValues(blocks_[bi]);

    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (size_t ri = 0; ri < residuals_.size(); ++ri) Accumulate(ri, offset, &H, &b);
    // Accumulate fills the upper triangle; mirror it.
    H.triangularView<Eigen::StrictlyLower>() = H.transpose();

    const int n_keep = n - n_marg;
    MarginalizationResult out;
    out.marginalized_dim = n_marg;
    const Eigen::MatrixXd H_mm_inv = PseudoInverse(H.topLeftCorner(n_marg, n_marg),
                                                   &out.marginalized_rank);
    const Eigen::MatrixXd H_km = H.bottomLeftCorner(n_keep, n_marg);
    const Eigen::MatrixXd H_km_Hmm_inv = H_km * H_mm_inv;
    out.H = H.bottomRightCorner(n_keep, n_keep) - H_km_Hmm_inv * H_km.transpose();
    out.H = 0.5 * (out.H + out.H.transpose()).eval();
    out.b = b.tail(n_keep) - H_km_Hmm_inv * b.head(n_marg);

    LinearizedPrior& prior = out.prior;
    for (int bi : order) {
      const BlockInfo& info = blocks_[bi];
      if (info.marginalize) continue;
      prior.blocks.push_back(info.values);
      prior.names.push_back(info.name);
      prior.charts.push_back(info.chart);
      prior.x0.push_back(
          Eigen::Map<const Eigen::VectorXd>(info.values, info.chart.AmbientSize()));
    }
    if (n_keep == 0) return out;  // everything touched was removed: empty prior

    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(out.H);
    if (eig.info() != Eigen::Success)
      throw std::runtime_error("Marginalizer::Marginalize: eigendecomposition of H* failed");
    const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
    const double floor = EigenvalueFloor(lambda);
    int rank = 0;
    for (Eigen::Index i = 0; i < lambda.size(); ++i) rank += lambda[i] > floor ? 1 : 0;
    const Eigen::MatrixXd V = eig.eigenvectors().rightCols(rank);
    const Eigen::VectorXd sqrt_lambda = lambda.tail(rank).cwiseSqrt();
    prior.J = sqrt_lambda.asDiagonal() * V.transpose();
    prior.r = sqrt_lambda.cwiseInverse().asDiagonal() * (V.transpose() * out.b);
    return out;
  }

 private:
  struct BlockInfo {
    double* values = nullptr;
    BlockChart chart;
    std::string name;
    bool marginalize = false;
  };
  struct ResidualInfo {
    std::shared_ptr<const ceres::CostFunction> cost;
    std::shared_ptr<const ceres::LossFunction> loss;
    std::vector<int> blocks;  // indices into blocks_
  };
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  static std::string AddressName(const double* p) {
    std::ostringstream os;
    os << "block@" << static_cast<const void*>(p);
    return os.str();
  }

  static Eigen::Quaterniond QuaternionOf(const BlockInfo& info) {
    const double* q = info.values + (info.chart.kind == BlockChart::Kind::kPose ? 3 : 0);
    return Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
  }

  static void CheckValues(const BlockInfo& info) {
    const Eigen::Map<const Eigen::VectorXd> x(info.values, info.chart.AmbientSize());
    if (!x.allFinite())
      throw std::invalid_argument("Marginalizer::Marginalize: block '" + info.name +
                                  "' has non-finite values");
    if (info.chart.kind != BlockChart::Kind::kEuclidean && !(QuaternionOf(info).norm() > 1e-12))
      throw std::invalid_argument("Marginalizer::Marginalize: quaternion of block '" +
                                  info.name + "' has zero norm");
  }

  double EigenvalueFloor(const Eigen::VectorXd& ascending) const {
    const double lambda_max = ascending.size() > 0 ? ascending[ascending.size() - 1] : 0.0;
    return std::max(options_.absolute_eigenvalue_floor,
                    options_.relative_eigenvalue_floor * lambda_max);
  }

  Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& A, int* rank) const {
    *rank = 0;
    if (A.rows() == 0) return A;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
    if (eig.info() != Eigen::Success)
      throw std::runtime_error("Marginalizer::Marginalize: eigendecomposition of H_mm failed");
    const Eigen::VectorXd& lambda = eig.eigenvalues();
    const double floor = EigenvalueFloor(lambda);
    Eigen::VectorXd inv = Eigen::VectorXd::Zero(lambda.size());
    for (Eigen::Index i = 0; i < lambda.size(); ++i)
      if (lambda[i] > floor) {
        inv[i] = 1.0 / lambda[i];
        ++*rank;
      }
    return eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  }

  // Evaluates residual `ri`, applies chart and loss, adds to the upper triangle of H and to b.
  void Accumulate(size_t ri, const std::vector<int>& offset, Eigen::MatrixXd* H,
                  Eigen::VectorXd* b) const {
    const ResidualInfo& res = residuals_[ri];
    const int m = res.cost->num_residuals();
    const size_t nb = res.blocks.size();
    std::vector<double*> params(nb);
    std::vector<RowMatrix> J_amb(nb);
    std::vector<double*> J_ptrs(nb);
    for (size_t i = 0; i < nb; ++i) {
      const BlockInfo& info = blocks_[res.blocks[i]];
      params[i] = info.values;
      J_amb[i].setZero(m, info.chart.AmbientSize());
      J_ptrs[i] = J_amb[i].data();
    }
    // Built only on error: names are strings, and this runs for every residual.
    auto where = [&] {
      std::string s = "Marginalizer::Marginalize: residual " + std::to_string(ri) + " (blocks ";
      for (size_t i = 0; i < nb; ++i) s += (i ? ", '" : "'") + blocks_[res.blocks[i]].name + "'";
      return s + ")";
    };
    Eigen::VectorXd r(m);
    if (!res.cost->Evaluate(params.data(), r.data(), J_ptrs.data()))
      throw std::invalid_argument(where() + ": Evaluate() returned false");
    if (!r.allFinite()) throw std::invalid_argument(where() + ": non-finite residual");

    std::vector<Eigen::MatrixXd> J(nb);  // tangent Jacobians
    for (size_t i = 0; i < nb; ++i) {
      const BlockInfo& info = blocks_[res.blocks[i]];
      if (!J_amb[i].allFinite())
        throw std::invalid_argument(where() + ": non-finite Jacobian for block '" + info.name +
                                    "'");
      switch (info.chart.kind) {
        case BlockChart::Kind::kEuclidean:
          J[i] = J_amb[i];
          break;
        case BlockChart::Kind::kPose:
          J[i].resize(m, 6);
          J[i].leftCols<3>() = J_amb[i].leftCols<3>();
          J[i].rightCols<3>() = J_amb[i].rightCols<4>() * RightPlusJacobian(QuaternionOf(info));
          break;
        case BlockChart::Kind::kQuaternion:
          J[i] = J_amb[i] * RightPlusJacobian(QuaternionOf(info));
          break;
      }
    }

    if (res.loss) {
      const double s = r.squaredNorm();
      double rho[3];
      res.loss->Evaluate(s, rho);
      if (!std::isfinite(rho[1]) || !std::isfinite(rho[2]) || rho[1] < 0.0)
        throw std::invalid_argument(where() + ": loss function returned rho' = " +
                                    std::to_string(rho[1]) + ", rho'' = " +
                                    std::to_string(rho[2]));
      const double sqrt_rho1 = std::sqrt(rho[1]);
      double residual_scaling = sqrt_rho1;
      double alpha_over_s = 0.0;
      // Same clamp as ceres::Corrector: no curvature term unless rho'' > 0.
      if (s > 0.0 && rho[2] > 0.0 && rho[1] > 0.0) {
        const double D = 1.0 + 2.0 * s * rho[2] / rho[1];
        const double alpha = 1.0 - std::sqrt(D);
        residual_scaling = sqrt_rho1 / (1.0 - alpha);
        alpha_over_s = alpha / s;
      }
      for (size_t i = 0; i < nb; ++i) {
        if (alpha_over_s != 0.0)
          J[i] -= alpha_over_s * r * (r.transpose() * J[i]);
        J[i] *= sqrt_rho1;
      }
      r *= residual_scaling;
    }

    for (size_t i = 0; i < nb; ++i) {
      const int oi = offset[res.blocks[i]];
      b->segment(oi, J[i].cols()).noalias() += J[i].transpose() * r;
      for (size_t j = 0; j < nb; ++j) {
        const int oj = offset[res.blocks[j]];
        if (oj < oi) continue;  // upper triangle only
        H->block(oi, oj, J[i].cols(), J[j].cols()).noalias() += J[i].transpose() * J[j];
      }
    }
  }

  MarginalizationOptions options_;
  std::vector<BlockInfo> blocks_;
  std::unordered_map<const double*, int> index_;
  std::vector<ResidualInfo> residuals_;
};

}  // namespace mdevio
