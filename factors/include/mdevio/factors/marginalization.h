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
// Fast path (MarginalizationOptions::exploit_structure, on by default), same
// result up to round-off:
//  - Marginalized blocks that share no residual with one another (the inverse
//    depths anchored in the removed frame) make H_mm = [[D, E], [Eᵀ, A]] with
//    D block diagonal. Step 4 eliminates each D_i by its Cholesky factor, then
//    the small dense remainder S = A - Eᵀ D⁻¹ E by Cholesky. That equals the
//    pseudo-inverse result exactly when every eigenvalue of H_mm passes the
//    threshold, which is checked, not assumed: λ_min(H_mm) >= 1/‖H_mm⁻¹‖_F
//    (from D⁻¹ and S⁻¹ in O(n_D n_A²)) must clear the threshold built from
//    λ_max(H_mm) <= ‖H_mm‖_F, with a round-off margin. Otherwise (H_mm
//    near-singular) the dense eigendecomposition runs. A D_i that is exactly
//    zero (no residual informs the block: an exact zero eigenvalue) is dropped.
//  - Step 5 starts with the Cholesky factor H* = L Lᵀ. If every eigenvalue of
//    H* passes the threshold (shown by λ_min >= 1/‖L⁻¹‖²_F against
//    λ_max <= ‖H*‖_F, or else by the eigenvalues alone), J_prior = Lᵀ and
//    r_prior = L⁻¹ b*: the same quadratic (J_prior is Λ^½ Vᵀ with its rows
//    rotated) at a fraction of the cost. Otherwise (a gauge freedom, a failed
//    Cholesky) the eigenvectors are computed as in step 5.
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
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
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
  // Block elimination of independent marginalized blocks and a Cholesky square
  // root of a full-rank H* (header comment, "Fast path"). false runs only the
  // dense eigendecompositions: the reference the fast path is tested against.
  bool exploit_structure = true;
};

struct MarginalizationResult {
  LinearizedPrior prior;         // feed to MarginalizationPriorFactor
  Eigen::MatrixXd H;             // Schur complement H* in the kept tangent chart
  Eigen::VectorXd b;             // b*, same chart (gradient convention)
  int marginalized_dim = 0;      // tangent size of the removed blocks
  int marginalized_rank = 0;     // eigenvalues of H_mm kept in its pseudo-inverse
  // True if H_mm was inverted by block elimination (fast path, its check
  // passed), false if by the dense eigendecomposition.
  bool block_elimination = false;
};

class Marginalizer {
 public:
  explicit Marginalizer(MarginalizationOptions options = {}) : options_(options) {}

  // Declares a block and its chart. `name` appears in error messages.
  void AddParameterBlock(double* values, BlockChart chart, std::string name = {}) {
    // The address name is built only when needed: formatting it for every
    // block was a tenth of a slide's cost.
    auto display = [&] { return name.empty() ? AddressName(values) : name; };
    if (values == nullptr)
      throw std::invalid_argument("Marginalizer::AddParameterBlock: null block '" + name + "'");
    if (chart.ambient_size <= 0 ||
        (chart.kind == BlockChart::Kind::kPose && chart.ambient_size != 7) ||
        (chart.kind == BlockChart::Kind::kQuaternion && chart.ambient_size != 4))
      throw std::invalid_argument("Marginalizer::AddParameterBlock: block '" + display() +
                                  "' has invalid chart " + chart.Describe());
    const auto it = index_.find(values);
    if (it != index_.end()) {
      const BlockInfo& old = blocks_[it->second];
      if (old.chart.kind != chart.kind || old.chart.ambient_size != chart.ambient_size)
        throw std::invalid_argument("Marginalizer::AddParameterBlock: block '" + display() +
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
    res.blocks.reserve(block_values.size());
    for (size_t i = 0; i < block_values.size(); ++i) {
      const auto it = index_.find(block_values[i]);
      if (it == index_.end())
        throw std::invalid_argument(where() + "parameter block " + std::to_string(i) + " (" +
                                    AddressName(block_values[i]) +
                                    ") was not declared with AddParameterBlock");
      const BlockInfo& info = blocks_[it->second];
      if (sizes[i] != info.chart.AmbientSize())
        throw std::invalid_argument(where() + "parameter block " + std::to_string(i) + " '" +
                                    NameOf(info) + "' has size " + std::to_string(sizes[i]) +
                                    " in the cost function but its chart is " +
                                    info.chart.Describe());
      for (int prev : res.blocks)
        if (prev == it->second)
          throw std::invalid_argument(where() + "block '" + NameOf(info) + "' is passed twice");
      res.blocks.push_back(it->second);
    }
    res.cost = std::move(cost);
    res.loss = std::move(loss);
    residuals_.push_back(std::move(res));
  }

  // Linearizes at the current block values and returns the prior (see header).
  MarginalizationResult Marginalize() const {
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
        if (b.marginalize) marked += (marked.empty() ? "'" : ", '") + NameOf(b) + "'";
      throw std::invalid_argument(
          marked.empty()
              ? "Marginalizer::Marginalize: nothing to marginalize (no block was marked with "
                "MarginalizeBlock)"
              : "Marginalizer::Marginalize: nothing to marginalize (no residual block touches "
                "the marked blocks " + marked + ")");
    }
    // Marginalized blocks first, then kept ones, each in declaration order.
    for (int pass = 0; pass < 2; ++pass)
      for (size_t i = 0; i < blocks_.size(); ++i)
        if (touched[i] && blocks_[i].marginalize == (pass == 0)) CheckValues(blocks_[i]);

    const Layout layout = MakeLayout(touched);
    System sys(layout);
    Scratch scratch;
    for (size_t ri = 0; ri < residuals_.size(); ++ri) Accumulate(ri, layout, &scratch, &sys);

    MarginalizationResult out;
    out.marginalized_dim = layout.n_d + layout.n_r;
    if (!(options_.exploit_structure && EliminateByBlocks(layout, sys, &out)))
      EliminateDense(layout, sys, &out);

    LinearizedPrior& prior = out.prior;
    for (size_t k = layout.dense.size() - layout.num_kept; k < layout.dense.size(); ++k) {
      const BlockInfo& info = blocks_[layout.dense[k]];
      prior.blocks.push_back(info.values);
      prior.names.push_back(NameOf(info));
      prior.charts.push_back(info.chart);
      prior.x0.push_back(
          Eigen::Map<const Eigen::VectorXd>(info.values, info.chart.AmbientSize()));
    }
    if (layout.n_k == 0) return out;  // everything touched was removed: empty prior
    FactorPrior(&out);
    return out;
  }

 private:
  struct BlockInfo {
    double* values = nullptr;
    BlockChart chart;
    std::string name;  // empty: named by address (NameOf)
    bool marginalize = false;
  };
  struct ResidualInfo {
    std::shared_ptr<const ceres::CostFunction> cost;
    std::shared_ptr<const ceres::LossFunction> loss;
    std::vector<int> blocks;  // indices into blocks_
  };
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using MapMatrix = Eigen::Map<Eigen::MatrixXd>;

  // Where each touched block lives in the accumulated system
  //   H = [[D, C], [Cᵀ, G]],  b = [b_d; b_g]
  // D: block diagonal over the independent marginalized blocks (no two share a
  // residual); G: dense over the other marginalized blocks (R), then the kept
  // ones (K). Without exploit_structure D is empty and G is the whole H.
  struct Layout {
    std::vector<int> independent;  // block indices, in D order
    std::vector<int> dense;        // block indices, in G order: R then K
    size_t num_kept = 0;           // trailing entries of `dense` that are kept
    std::vector<int> slot;         // per block: index into `independent`, or -1
    std::vector<int> offset;       // per block: first row in D or in G
    std::vector<int> d_storage;    // per independent block: start of D_i in System::D
    int d_total = 0;               // size of System::D
    int n_d = 0, n_r = 0, n_k = 0;  // tangent sizes of D, R, K
  };
  struct System {
    explicit System(const Layout& L)
        : D(static_cast<size_t>(L.d_total), 0.0),
          C(Eigen::MatrixXd::Zero(L.n_d, L.n_r + L.n_k)),
          G(Eigen::MatrixXd::Zero(L.n_r + L.n_k, L.n_r + L.n_k)),
          b_d(Eigen::VectorXd::Zero(L.n_d)),
          b_g(Eigen::VectorXd::Zero(L.n_r + L.n_k)) {}
    std::vector<double> D;  // the D_i, column-major, one after another
    Eigen::MatrixXd C;
    Eigen::MatrixXd G;      // upper triangle (and full diagonal blocks)
    Eigen::VectorXd b_d, b_g;
  };
  // Per-residual buffers, grown once and reused: the evaluation of several
  // hundred small residuals must not allocate each time.
  struct Scratch {
    std::vector<double*> params, J_ptrs;
    std::vector<double> J_amb, J, r, JtJ;
    std::vector<int> col;
  };

  static size_t Square(int n) { return static_cast<size_t>(n) * static_cast<size_t>(n); }

  static std::string AddressName(const double* p) {
    char buf[48];
    std::snprintf(buf, sizeof(buf), "block@%p", static_cast<const void*>(p));
    return buf;
  }
  static std::string NameOf(const BlockInfo& info) {
    return info.name.empty() ? AddressName(info.values) : info.name;
  }

  static Eigen::Quaterniond QuaternionOf(const BlockInfo& info) {
    const double* q = info.values + (info.chart.kind == BlockChart::Kind::kPose ? 3 : 0);
    return Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
  }

  static void CheckValues(const BlockInfo& info) {
    const Eigen::Map<const Eigen::VectorXd> x(info.values, info.chart.AmbientSize());
    if (!x.allFinite())
      throw std::invalid_argument("Marginalizer::Marginalize: block '" + NameOf(info) +
                                  "' has non-finite values");
    if (info.chart.kind != BlockChart::Kind::kEuclidean && !(QuaternionOf(info).norm() > 1e-12))
      throw std::invalid_argument("Marginalizer::Marginalize: quaternion of block '" +
                                  NameOf(info) + "' has zero norm");
  }

  double EigenvalueFloor(double lambda_max) const {
    return std::max(options_.absolute_eigenvalue_floor,
                    options_.relative_eigenvalue_floor * lambda_max);
  }
  double EigenvalueFloor(const Eigen::VectorXd& ascending) const {
    return EigenvalueFloor(ascending.size() > 0 ? ascending[ascending.size() - 1] : 0.0);
  }

  // Picks the independent set greedily, smallest blocks first (inverse depths
  // before poses), so that a block joins it only if it shares no residual with
  // a block already in it.
  Layout MakeLayout(const std::vector<bool>& touched) const {
    const int nb = static_cast<int>(blocks_.size());
    Layout L;
    L.slot.assign(nb, -1);
    L.offset.assign(nb, -1);
    std::vector<char> independent(nb, 0);
    if (options_.exploit_structure) {
      // Residuals of each block, compressed rows.
      std::vector<int> start(nb + 1, 0);
      for (const ResidualInfo& res : residuals_)
        for (int bi : res.blocks) ++start[bi + 1];
      for (int i = 0; i < nb; ++i) start[i + 1] += start[i];
      std::vector<int> fill(start.begin(), start.end() - 1), res_of(start[nb]);
      for (size_t ri = 0; ri < residuals_.size(); ++ri)
        for (int bi : residuals_[ri].blocks) res_of[fill[bi]++] = static_cast<int>(ri);
      std::vector<int> candidates;
      for (int i = 0; i < nb; ++i)
        if (touched[i] && blocks_[i].marginalize) candidates.push_back(i);
      std::stable_sort(candidates.begin(), candidates.end(), [&](int a, int b) {
        return blocks_[a].chart.TangentSize() < blocks_[b].chart.TangentSize();
      });
      for (int c : candidates) {
        bool free = true;
        for (int k = start[c]; k < start[c + 1] && free; ++k)
          for (int bj : residuals_[res_of[k]].blocks) free = free && !(bj != c && independent[bj]);
        independent[c] = free ? 1 : 0;
      }
    }
    for (int i = 0; i < nb; ++i) {
      if (!touched[i]) continue;
      const int t = blocks_[i].chart.TangentSize();
      if (independent[i]) {
        L.slot[i] = static_cast<int>(L.independent.size());
        L.independent.push_back(i);
        L.offset[i] = L.n_d;
        L.d_storage.push_back(L.d_total);
        L.d_total += static_cast<int>(Square(t));
        L.n_d += t;
      }
    }
    for (int pass = 0; pass < 2; ++pass)
      for (int i = 0; i < nb; ++i) {
        if (!touched[i] || independent[i] || blocks_[i].marginalize != (pass == 0)) continue;
        L.offset[i] = L.n_r + L.n_k;
        L.dense.push_back(i);
        (pass == 0 ? L.n_r : L.n_k) += blocks_[i].chart.TangentSize();
        if (pass == 1) ++L.num_kept;
      }
    return L;
  }

  // Evaluates residual `ri`, applies chart and loss, and adds J̃ᵀJ̃, J̃ᵀr̃ to
  // the system (upper triangle of G; D_i and C in full).
  void Accumulate(size_t ri, const Layout& L, Scratch* s, System* sys) const {
    const ResidualInfo& res = residuals_[ri];
    const int m = res.cost->num_residuals();
    const size_t nb = res.blocks.size();
    int amb_total = 0, t = 0;
    s->params.resize(nb);
    s->J_ptrs.resize(nb);
    s->col.resize(nb);
    for (size_t i = 0; i < nb; ++i) {
      const BlockInfo& info = blocks_[res.blocks[i]];
      s->params[i] = info.values;
      s->col[i] = t;
      amb_total += info.chart.AmbientSize();
      t += info.chart.TangentSize();
    }
    auto grow = [](std::vector<double>* v, size_t n) {
      if (v->size() < n) v->resize(n);
    };
    grow(&s->J_amb, static_cast<size_t>(m) * amb_total);
    grow(&s->J, static_cast<size_t>(m) * t);
    grow(&s->r, m);
    grow(&s->JtJ, Square(t));
    std::fill(s->J_amb.begin(), s->J_amb.begin() + static_cast<size_t>(m) * amb_total, 0.0);
    for (size_t i = 0, at = 0; i < nb; ++i) {
      s->J_ptrs[i] = s->J_amb.data() + at;
      at += static_cast<size_t>(m) * blocks_[res.blocks[i]].chart.AmbientSize();
    }
    // Built only on error: names are strings, and this runs for every residual.
    auto where = [&] {
      std::string msg = "Marginalizer::Marginalize: residual " + std::to_string(ri) + " (blocks ";
      for (size_t i = 0; i < nb; ++i)
        msg += (i ? ", '" : "'") + NameOf(blocks_[res.blocks[i]]) + "'";
      return msg + ")";
    };
    Eigen::Map<Eigen::VectorXd> r(s->r.data(), m);
    if (!res.cost->Evaluate(s->params.data(), r.data(), s->J_ptrs.data()))
      throw std::invalid_argument(where() + ": Evaluate() returned false");
    if (!r.allFinite()) throw std::invalid_argument(where() + ": non-finite residual");

    MapMatrix J(s->J.data(), m, t);  // tangent Jacobian, blocks side by side
    for (size_t i = 0; i < nb; ++i) {
      const BlockInfo& info = blocks_[res.blocks[i]];
      const Eigen::Map<const RowMatrix> J_amb(s->J_ptrs[i], m, info.chart.AmbientSize());
      if (!J_amb.allFinite())
        throw std::invalid_argument(where() + ": non-finite Jacobian for block '" +
                                    NameOf(info) + "'");
      const int c = s->col[i];
      switch (info.chart.kind) {
        case BlockChart::Kind::kEuclidean:
          J.middleCols(c, info.chart.ambient_size) = J_amb;
          break;
        case BlockChart::Kind::kPose:
          J.middleCols<3>(c) = J_amb.leftCols<3>();
          J.middleCols<3>(c + 3).noalias() =
              J_amb.rightCols<4>() * RightPlusJacobian(QuaternionOf(info));
          break;
        case BlockChart::Kind::kQuaternion:
          J.middleCols<3>(c).noalias() = J_amb * RightPlusJacobian(QuaternionOf(info));
          break;
      }
    }

    if (res.loss) {
      const double sq = r.squaredNorm();
      double rho[3];
      res.loss->Evaluate(sq, rho);
      if (!std::isfinite(rho[1]) || !std::isfinite(rho[2]) || rho[1] < 0.0)
        throw std::invalid_argument(where() + ": loss function returned rho' = " +
                                    std::to_string(rho[1]) + ", rho'' = " +
                                    std::to_string(rho[2]));
      const double sqrt_rho1 = std::sqrt(rho[1]);
      double residual_scaling = sqrt_rho1;
      // Same clamp as ceres::Corrector: no curvature term unless rho'' > 0.
      if (sq > 0.0 && rho[2] > 0.0 && rho[1] > 0.0) {
        const double D = 1.0 + 2.0 * sq * rho[2] / rho[1];
        const double alpha = 1.0 - std::sqrt(D);
        residual_scaling = sqrt_rho1 / (1.0 - alpha);
        const Eigen::RowVectorXd rJ = r.transpose() * J;
        J.noalias() -= (alpha / sq) * r * rJ;
      }
      J *= sqrt_rho1;
      r *= residual_scaling;
    }

    // Few rows (reprojection 2, IMU 15): each needed block J_iᵀJ_j straight
    // into its destination by a coefficient loop, skipping GEMM's set-up and
    // the lower triangle. Many rows (the previous prior): one SYRK, mirrored, then copied.
    const bool direct = m <= 16;
    MapMatrix JtJ(s->JtJ.data(), t, t);
    if (!direct) {
      JtJ.triangularView<Eigen::Upper>().setZero();
      JtJ.selfadjointView<Eigen::Upper>().rankUpdate(J.transpose());
      JtJ.triangularView<Eigen::StrictlyLower>() = JtJ.transpose();
    }
    for (size_t i = 0; i < nb; ++i) {
      const int bi = res.blocks[i], ti = blocks_[bi].chart.TangentSize(), ci = s->col[i];
      const int oi = L.offset[bi];
      const bool di = L.slot[bi] >= 0;
      (di ? sys->b_d : sys->b_g).segment(oi, ti).noalias() += J.middleCols(ci, ti).transpose() * r;
      for (size_t j = 0; j < nb; ++j) {
        const int bj = res.blocks[j], tj = blocks_[bj].chart.TangentSize(), cj = s->col[j];
        const int oj = L.offset[bj];
        const bool dj = L.slot[bj] >= 0;
        auto add = [&](auto dest) {
          if (direct) {
            dest.noalias() += J.middleCols(ci, ti).transpose().lazyProduct(J.middleCols(cj, tj));
          } else {
            dest += JtJ.block(ci, cj, ti, tj);
          }
        };
        // Destination: D_i (the same independent block: no residual touches
        // two), C (independent row block), or G's upper triangle.
        if (di && dj)
          add(MapMatrix(sys->D.data() + L.d_storage[L.slot[bi]], ti, ti));
        else if (di)
          add(sys->C.block(oi, oj, ti, tj));
        else if (!dj && oj >= oi)
          add(sys->G.block(oi, oj, ti, tj));
      }
    }
  }

  // Reference path: H assembled densely, H_mm⁺ by eigendecomposition.
  void EliminateDense(const Layout& L, const System& sys, MarginalizationResult* out) const {
    const int n_marg = L.n_d + L.n_r, n_keep = L.n_k, n = n_marg + n_keep;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (size_t s = 0; s < L.independent.size(); ++s) {
      const int o = L.offset[L.independent[s]];
      const int t = blocks_[L.independent[s]].chart.TangentSize();
      H.block(o, o, t, t) =
          Eigen::Map<const Eigen::MatrixXd>(sys.D.data() + L.d_storage[s], t, t);
    }
    H.topRightCorner(L.n_d, n - L.n_d) = sys.C;
    H.bottomRightCorner(n - L.n_d, n - L.n_d) = sys.G;
    // Accumulation filled the upper triangle; mirror it.
    H.triangularView<Eigen::StrictlyLower>() = H.transpose();
    Eigen::VectorXd b(n);
    b << sys.b_d, sys.b_g;

    const Eigen::MatrixXd H_mm_inv = PseudoInverse(H.topLeftCorner(n_marg, n_marg),
                                                   &out->marginalized_rank);
    const Eigen::MatrixXd H_km = H.bottomLeftCorner(n_keep, n_marg);
    const Eigen::MatrixXd H_km_Hmm_inv = H_km * H_mm_inv;
    out->H = H.bottomRightCorner(n_keep, n_keep) - H_km_Hmm_inv * H_km.transpose();
    out->H = 0.5 * (out->H + out->H.transpose()).eval();
    out->b = b.tail(n_keep) - H_km_Hmm_inv * b.head(n_marg);
    out->block_elimination = false;
  }

  // Fast path (header comment). Returns false, leaving `out` untouched, when
  // the check on H_mm fails; the dense path then runs.
  bool EliminateByBlocks(const Layout& L, const System& sys, MarginalizationResult* out) const {
    const int n_d = L.n_d, n_r = L.n_r, n_k = L.n_k, n_g = n_r + n_k;
    // 1. D_i = L_i L_iᵀ; W = L⁻¹ C and w = L⁻¹ b_d row block by row block, and
    //    F = D⁻¹ E (E = C's R columns) for the check.
    Eigen::MatrixXd W(n_d, n_g), F(n_d, n_r), F_scaled(n_d, n_r);  // F_scaled = D^-½ F
    // Without R blocks F has no columns and its null data must not be offset (a row block of
    // an empty matrix is pointer arithmetic on null, which UBSan reports).
    const bool has_r = n_r > 0;
    Eigen::VectorXd w(n_d);
    double h_norm2 = 0.0, d_inv_norm2 = 0.0;  // ‖H_mm‖²_F, ‖D⁻¹‖²_F
    int zero_dims = 0;
    for (size_t s = 0; s < L.independent.size(); ++s) {
      const int o = L.offset[L.independent[s]];
      const int t = blocks_[L.independent[s]].chart.TangentSize();
      const Eigen::Map<const Eigen::MatrixXd> Di(sys.D.data() + L.d_storage[s], t, t);
      h_norm2 += Di.squaredNorm();
      if (Di.isZero(0.0)) {
        // No residual informs this block (an exact zero eigenvalue; H is PSD,
        // so its rows in C are zero too): it drops out, as in the dense path.
        W.middleRows(o, t).setZero();
        if (has_r) {
          F.middleRows(o, t).setZero();
          F_scaled.middleRows(o, t).setZero();
        }
        w.segment(o, t).setZero();
        zero_dims += t;
        continue;
      }
      if (t == 1) {
        const double d = Di(0, 0);
        if (!(d > 0.0)) return false;
        const double l = std::sqrt(d);
        W.row(o) = sys.C.row(o) / l;
        w[o] = sys.b_d[o] / l;
        if (has_r) {
          F.row(o) = sys.C.row(o).head(n_r) / d;
          F_scaled.row(o) = F.row(o) / l;
        }
        d_inv_norm2 += 1.0 / (d * d);
      } else {
        const Eigen::LLT<Eigen::MatrixXd> llt(Di);
        if (llt.info() != Eigen::Success) return false;
        const Eigen::MatrixXd Di_inv = llt.solve(Eigen::MatrixXd::Identity(t, t));
        W.middleRows(o, t) = llt.matrixL().solve(sys.C.middleRows(o, t));
        w.segment(o, t) = llt.matrixL().solve(sys.b_d.segment(o, t));
        if (has_r) {
          F.middleRows(o, t) = Di_inv * sys.C.middleRows(o, t).leftCols(n_r);
          F_scaled.middleRows(o, t) = llt.matrixU().solve(F.middleRows(o, t));
        }
        d_inv_norm2 += Di_inv.squaredNorm();
      }
    }
    // 2. Schur complement of D: G' = G - WᵀW, b' = b_g - Wᵀw.
    Eigen::MatrixXd G = sys.G;
    if (n_d > 0) G.selfadjointView<Eigen::Upper>().rankUpdate(W.transpose(), -1.0);
    Eigen::VectorXd bg = sys.b_g;
    bg.noalias() -= W.transpose() * w;

    // 3. The dense remainder S = G'_RR = L_S L_Sᵀ.
    const Eigen::MatrixXd S = G.topLeftCorner(n_r, n_r).selfadjointView<Eigen::Upper>();
    const Eigen::LLT<Eigen::MatrixXd> llt_S(S);
    if (n_r > 0 && llt_S.info() != Eigen::Success) return false;
    const Eigen::MatrixXd S_inv = llt_S.solve(Eigen::MatrixXd::Identity(n_r, n_r));
    if (!S_inv.allFinite()) return false;

    // 4. The check. With F = D⁻¹E,
    //    H_mm⁻¹ = [[D⁻¹ + F S⁻¹ Fᵀ, -F S⁻¹], [-S⁻¹ Fᵀ, S⁻¹]], so
    //    ‖H_mm⁻¹‖²_F = ‖D⁻¹‖² + 2 tr(S⁻¹ FᵀD⁻¹F) + tr((S⁻¹FᵀF)²)
    //                 + 2 tr(S⁻¹ FᵀF S⁻¹) + ‖S⁻¹‖²   (every term >= 0).
    const Eigen::MatrixXd A = sys.G.topLeftCorner(n_r, n_r).selfadjointView<Eigen::Upper>();
    h_norm2 += A.squaredNorm() + 2.0 * sys.C.leftCols(n_r).squaredNorm();
    const Eigen::MatrixXd FtF = F.transpose() * F;
    const Eigen::MatrixXd FtDF = F_scaled.transpose() * F_scaled;
    const Eigen::MatrixXd P = S_inv * FtF;
    const double inv_norm2 = d_inv_norm2 + 2.0 * (S_inv.array() * FtDF.array()).sum() +
                             (P.array() * P.transpose().array()).sum() +
                             2.0 * (P.array() * S_inv.array()).sum() + S_inv.squaredNorm();
    const double lambda_max_bound = std::sqrt(h_norm2);
    const double lambda_min_bound = 1.0 / std::sqrt(inv_norm2);
    // Margin: the dense path's own eigenvalues carry O(n eps λ_max) round-off.
    const double margin = 64.0 * (n_d + n_r) * std::numeric_limits<double>::epsilon() *
                          lambda_max_bound;
    if (!(lambda_min_bound > 2.0 * EigenvalueFloor(lambda_max_bound) + margin)) return false;

    // 5. Schur complement of S on the kept blocks.
    Eigen::MatrixXd H = G.bottomRightCorner(n_k, n_k);
    Eigen::VectorXd b = bg.tail(n_k);
    if (n_r > 0) {
      const Eigen::MatrixXd X = llt_S.matrixL().solve(G.topRightCorner(n_r, n_k));
      const Eigen::VectorXd y = llt_S.matrixL().solve(bg.head(n_r));
      H.selfadjointView<Eigen::Upper>().rankUpdate(X.transpose(), -1.0);
      b.noalias() -= X.transpose() * y;
    }
    H.triangularView<Eigen::StrictlyLower>() = H.transpose();
    out->H = std::move(H);
    out->b = std::move(b);
    out->marginalized_rank = n_d + n_r - zero_dims;
    out->block_elimination = true;
    return true;
  }

  // Step 5: J_prior, r_prior from H*, b*.
  void FactorPrior(MarginalizationResult* out) const {
    LinearizedPrior& prior = out->prior;
    const Eigen::Index n_keep = out->H.rows();
    if (options_.exploit_structure) {
      const Eigen::LLT<Eigen::MatrixXd> llt(out->H);
      if (llt.info() == Eigen::Success && FullRank(out->H, llt)) {
        prior.J = llt.matrixU();
        prior.r = llt.matrixL().solve(out->b);
        if (prior.J.allFinite() && prior.r.allFinite()) return;
      }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(out->H);
    if (eig.info() != Eigen::Success)
      throw std::runtime_error("Marginalizer::Marginalize: eigendecomposition of H* failed");
    const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
    const double floor = EigenvalueFloor(lambda);
    int rank = 0;
    for (Eigen::Index i = 0; i < n_keep; ++i) rank += lambda[i] > floor ? 1 : 0;
    const Eigen::MatrixXd V = eig.eigenvectors().rightCols(rank);
    const Eigen::VectorXd sqrt_lambda = lambda.tail(rank).cwiseSqrt();
    prior.J = sqrt_lambda.asDiagonal() * V.transpose();
    prior.r = sqrt_lambda.cwiseInverse().asDiagonal() * (V.transpose() * out->b);
  }

  // Whether every eigenvalue of H* = L Lᵀ passes the threshold. Cheap check
  // first: λ_min >= 1/tr(H*⁻¹) = 1/‖L⁻¹‖²_F against the threshold from
  // λ_max <= ‖H*‖_F (margin as in EliminateByBlocks); if that is
  // inconclusive, the eigenvalues themselves (no eigenvectors).
  bool FullRank(const Eigen::MatrixXd& H, const Eigen::LLT<Eigen::MatrixXd>& llt) const {
    const Eigen::Index n = H.rows();
    const double lambda_max_bound = H.norm();
    Eigen::MatrixXd L_inv = Eigen::MatrixXd::Identity(n, n);
    llt.matrixL().solveInPlace(L_inv);
    const double lambda_min_bound = 1.0 / L_inv.squaredNorm();
    const double margin =
        64.0 * static_cast<double>(n) * std::numeric_limits<double>::epsilon() * lambda_max_bound;
    if (lambda_min_bound > 2.0 * EigenvalueFloor(lambda_max_bound) + margin) return true;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, Eigen::EigenvaluesOnly);
    if (eig.info() != Eigen::Success)
      throw std::runtime_error("Marginalizer::Marginalize: eigendecomposition of H* failed");
    return eig.eigenvalues()[0] > EigenvalueFloor(eig.eigenvalues());  // ascending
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

  MarginalizationOptions options_;
  std::vector<BlockInfo> blocks_;
  std::unordered_map<const double*, int> index_;
  std::vector<ResidualInfo> residuals_;
};

}  // namespace mdevio
