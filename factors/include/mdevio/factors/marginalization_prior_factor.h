// The linearized prior left behind by marginalization, and the Ceres cost
// function that re-adds it to the next window's problem.
//
//   r(x) = r_prior + J_prior · (x ⊟ x0)
//
// x0 is the linearization point of the kept blocks (copied values), and ⊟ is
// the project chart (so3.h), block by block:
//   Euclidean(n):  δ = x - x0
//   Pose (7):      δp = p - p0,  δθ = Log(q0⁻¹ ⊗ q)    (tangent order: δp, δθ)
//   Quaternion(4): δθ = Log(q0⁻¹ ⊗ q)
// so that x = x0 ⊞ δ with p0 + δp and q0 ⊗ Exp(δθ), the right perturbation used
// by every factor. Jacobians are exact ambient derivatives: for the rotation
// d Log(q0⁻¹ q)/dδθ_right = JrInv(δθ), lifted to (x, y, z, w) with
// RightTangentToAmbient(q / |q|) / |q| (the residual depends on q / |q| only),
// so the factor is correct under PoseManifold or any other valid manifold.
//
// Usage, after Marginalizer::Marginalize() (marginalization.h):
//   auto* prior = new mdevio::MarginalizationPriorFactor(result.prior);
//   problem.AddResidualBlock(prior, nullptr, result.prior.blocks);
// If the estimator moves its state arrays when the window slides, pass the new
// addresses of the same blocks, in the same order, instead of prior.blocks.
//
// Evaluate allocates nothing: the Euclidean parts and p0 are folded into one
// constant vector at construction, so r = c + Σ J_i · x_i + Σ J_θ · δθ.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/cost_function.h>

#include "mdevio/factors/so3.h"

namespace mdevio {

// How a parameter block is perturbed; fixes its ambient and tangent sizes.
struct BlockChart {
  enum class Kind { kEuclidean, kPose, kQuaternion };

  static BlockChart Euclidean(int n) { return BlockChart{Kind::kEuclidean, n}; }
  static BlockChart Pose() { return BlockChart{Kind::kPose, 7}; }
  static BlockChart Quaternion() { return BlockChart{Kind::kQuaternion, 4}; }

  int AmbientSize() const { return ambient_size; }
  int TangentSize() const {
    switch (kind) {
      case Kind::kPose: return 6;
      case Kind::kQuaternion: return 3;
      case Kind::kEuclidean: break;
    }
    return ambient_size;
  }
  std::string Describe() const {
    switch (kind) {
      case Kind::kPose: return "Pose(7)";
      case Kind::kQuaternion: return "Quaternion(4)";
      case Kind::kEuclidean: break;
    }
    return "Euclidean(" + std::to_string(ambient_size) + ")";
  }

  Kind kind = Kind::kEuclidean;
  int ambient_size = 0;
};

// r_prior + J_prior · (x ⊟ x0) over the kept blocks, in block order.
struct LinearizedPrior {
  std::vector<double*> blocks;        // kept blocks' addresses when it was built
  std::vector<std::string> names;     // for error messages
  std::vector<BlockChart> charts;
  std::vector<Eigen::VectorXd> x0;    // linearization point (ambient copies)
  Eigen::MatrixXd J;                  // rank x (sum of tangent sizes)
  Eigen::VectorXd r;                  // rank

  int Rank() const { return static_cast<int>(r.size()); }
  int TangentDim() const {
    int n = 0;
    for (const auto& c : charts) n += c.TangentSize();
    return n;
  }
};

class MarginalizationPriorFactor final : public ceres::CostFunction {
 public:
  // Copies what it needs from `prior`; throws std::invalid_argument if it is
  // inconsistent or empty (rank 0: Ceres cannot hold a residual of size 0).
  explicit MarginalizationPriorFactor(const LinearizedPrior& prior) {
    const size_t nb = prior.blocks.size();
    if (nb == 0 || prior.Rank() == 0)
      throw std::invalid_argument(
          "MarginalizationPriorFactor: the prior is empty (no kept block or rank 0)");
    if (prior.charts.size() != nb || prior.x0.size() != nb)
      throw std::invalid_argument(
          "MarginalizationPriorFactor: blocks, charts and x0 have different lengths");
    if (prior.J.rows() != prior.r.size() || prior.J.cols() != prior.TangentDim())
      throw std::invalid_argument(
          "MarginalizationPriorFactor: J_prior is " + std::to_string(prior.J.rows()) + "x" +
          std::to_string(prior.J.cols()) + " but r_prior has " + std::to_string(prior.r.size()) +
          " rows and the kept blocks have tangent size " + std::to_string(prior.TangentDim()));
    if (!prior.J.allFinite() || !prior.r.allFinite())
      throw std::invalid_argument("MarginalizationPriorFactor: J_prior or r_prior is not finite");

    J_ = prior.J;
    c_ = prior.r;
    set_num_residuals(prior.Rank());
    int offset = 0;
    for (size_t i = 0; i < nb; ++i) {
      const BlockChart& chart = prior.charts[i];
      const Eigen::VectorXd& x0 = prior.x0[i];
      const std::string name = i < prior.names.size() ? prior.names[i] : std::to_string(i);
      if (x0.size() != chart.AmbientSize() || !x0.allFinite())
        throw std::invalid_argument("MarginalizationPriorFactor: x0 of block '" + name +
                                    "' has size " + std::to_string(x0.size()) +
                                    " or non-finite values; its chart is " + chart.Describe());
      Block b;
      b.kind = chart.kind;
      b.ambient_size = chart.AmbientSize();
      b.tangent_offset = offset;
      if (chart.kind == BlockChart::Kind::kEuclidean) {
        c_.noalias() -= J_.middleCols(offset, b.ambient_size) * x0;
      } else {
        const int q_at = chart.kind == BlockChart::Kind::kPose ? 3 : 0;
        const int rot_offset = offset + q_at;
        if (chart.kind == BlockChart::Kind::kPose)
          c_.noalias() -= J_.middleCols<3>(offset) * x0.head<3>();
        const Eigen::Quaterniond q0(x0[q_at + 3], x0[q_at], x0[q_at + 1], x0[q_at + 2]);
        if (!(q0.norm() > 1e-12))
          throw std::invalid_argument("MarginalizationPriorFactor: quaternion x0 of block '" +
                                      name + "' has zero norm");
        b.q0_inv = q0.normalized().conjugate();
        b.rot_offset = rot_offset;
      }
      blocks_.push_back(b);
      mutable_parameter_block_sizes()->push_back(b.ambient_size);
      offset += chart.TangentSize();
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Index m = c_.size();
    Eigen::Map<Eigen::VectorXd> r(residuals, m);
    r = c_;
    for (size_t i = 0; i < blocks_.size(); ++i) {
      const Block& b = blocks_[i];
      const double* x = parameters[i];
      double* jac = jacobians != nullptr ? jacobians[i] : nullptr;
      if (b.kind == BlockChart::Kind::kEuclidean) {
        r.noalias() += J_.middleCols(b.tangent_offset, b.ambient_size) *
                       Eigen::Map<const Eigen::VectorXd>(x, b.ambient_size);
        if (jac != nullptr)
          Eigen::Map<RowMatrix>(jac, m, b.ambient_size) =
              J_.middleCols(b.tangent_offset, b.ambient_size);
        continue;
      }
      const bool is_pose = b.kind == BlockChart::Kind::kPose;
      const double* q_ptr = is_pose ? x + 3 : x;
      const Eigen::Map<const Eigen::Quaterniond> q_raw(q_ptr);
      const double q_norm = q_raw.norm();
      if (!(q_norm > 1e-12) || !std::isfinite(q_norm)) return false;
      const Eigen::Quaterniond q(q_raw.coeffs() / q_norm);
      const Eigen::Vector3d d_theta = LogQ(Eigen::Quaterniond(b.q0_inv * q));
      if (is_pose)
        r.noalias() += J_.middleCols<3>(b.tangent_offset) * Eigen::Map<const Eigen::Vector3d>(x);
      r.noalias() += J_.middleCols<3>(b.rot_offset) * d_theta;
      if (jac != nullptr) {
        Eigen::Map<RowMatrix> J_amb(jac, m, b.ambient_size);
        if (is_pose) J_amb.leftCols<3>() = J_.middleCols<3>(b.tangent_offset);
        const Eigen::Matrix<double, 3, 4> d_theta_d_q =
            RightJacobianInverse(d_theta) * RightTangentToAmbient(q) / q_norm;
        J_amb.rightCols<4>() = J_.middleCols<3>(b.rot_offset).lazyProduct(d_theta_d_q);
      }
    }
    return r.allFinite();
  }

 private:
  struct Block {
    BlockChart::Kind kind = BlockChart::Kind::kEuclidean;
    int ambient_size = 0;
    int tangent_offset = 0;  // first column of this block in J_
    int rot_offset = 0;      // first rotation column (rotation blocks only)
    Eigen::Quaterniond q0_inv = Eigen::Quaterniond::Identity();
  };

  Eigen::MatrixXd J_;  // column-major: each block's columns are contiguous
  Eigen::VectorXd c_;  // r_prior - J_euclidean · x0_euclidean (incl. positions)
  std::vector<Block> blocks_;
};

}  // namespace mdevio
