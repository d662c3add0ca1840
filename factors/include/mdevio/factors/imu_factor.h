// IMU factor between keyframes i and j over blocks
//   (pose_i [p q] 7, speed_bias_i [v ba bg] 9, pose_j 7, speed_bias_j 9),
// residual (15) = U · [r_p r_θ r_v r_ba r_bg] with U the preintegration's
// cached square-root information (the r_I term of paper eqs. 1 and 7):
//   r_p  = R_i^T (p_j - p_i - v_i T - g T^2 / 2) - α~
//   r_θ  = Log(γ~^-1 · q_i^-1 · q_j)
//   r_v  = R_i^T (v_j - v_i - g T) - β~
//   r_ba = ba_j - ba_i,  r_bg = bg_j - bg_i
// where α~, β~, γ~ are the deltas corrected to first order for (ba_i, bg_i).
//
// Chart: right perturbation, R(q ⊞ δθ) = R(q) Exp(δθ) (so3.h); Jacobians are
// derived in that chart and returned exactly in ambient quaternion coordinates.
//
// Why Log and not VINS-Mono's 2·vec(error quaternion): the covariance is
// propagated in the chart γ = γ^ Exp(δθ), and Log is that chart's coordinate,
// so the weighting is consistent at any error size; 2·vec agrees only to first
// order and saturates (2 sin(θ/2)) for large errors. The extra cost is one atan2
// and Jr^-1, small next to the 15x15 whitening.
//
// Usage:
//   auto pre = std::make_shared<ImuPreintegration>(IntegrateImuInterval(...));
//   problem.AddResidualBlock(new ImuFactor(pre), nullptr, pose_i, sb_i, pose_j, sb_j);
//   problem.SetManifold(pose_i, new PoseManifold);  // likewise pose_j
// Between solves: if (pre->NeedsRepropagation(ba_i, bg_i)) pre->Repropagate(ba_i, bg_i);
// (the factor reads the preintegration, so it sees the new values).
#pragma once

#include <algorithm>
#include <memory>
#include <stdexcept>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/factors/so3.h"

namespace mdevio {

namespace imu_factor_detail {
inline std::shared_ptr<const ImuPreintegration> RequireFinalized(
    std::shared_ptr<const ImuPreintegration> pre) {
  if (!pre) throw std::invalid_argument("ImuFactor: preintegration is null");
  if (!pre->finalized()) {
    throw std::invalid_argument(
        "ImuFactor: preintegration is not finalized (call Finalize() after the last Integrate())");
  }
  return pre;
}
}  // namespace imu_factor_detail

// Scalar-templated residual for ceres::AutoDiffCostFunction (same math as ImuFactor).
class ImuResidual {
 public:
  explicit ImuResidual(std::shared_ptr<const ImuPreintegration> pre)
      : pre_(imu_factor_detail::RequireFinalized(std::move(pre))) {}

  template <typename T>
  bool operator()(const T* const pose_i, const T* const sb_i, const T* const pose_j,
                  const T* const sb_j, T* residual) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    using Quat = Eigen::Quaternion<T>;
    const Eigen::Map<const Vec3> p_i(pose_i), p_j(pose_j);
    const Eigen::Map<const Vec3> v_i(sb_i), ba_i(sb_i + 3), bg_i(sb_i + 6);
    const Eigen::Map<const Vec3> v_j(sb_j), ba_j(sb_j + 3), bg_j(sb_j + 6);
    Quat q_i = Eigen::Map<const Quat>(pose_i + 3);
    Quat q_j = Eigen::Map<const Quat>(pose_j + 3);
    const T n_i = q_i.norm(), n_j = q_j.norm();
    if (!(n_i > T(0)) || !(n_j > T(0))) return false;
    q_i.coeffs() /= n_i;
    q_j.coeffs() /= n_j;

    const ImuPreintegration& pre = *pre_;
    const auto& J = pre.bias_jacobian();
    const Vec3 dba = ba_i - pre.ba_lin().cast<T>();
    const Vec3 dbg = bg_i - pre.bg_lin().cast<T>();
    const Vec3 alpha = pre.delta_p().cast<T>() + J.block<3, 3>(kImuP, 0).cast<T>() * dba +
                       J.block<3, 3>(kImuP, 3).cast<T>() * dbg;
    const Vec3 beta = pre.delta_v().cast<T>() + J.block<3, 3>(kImuV, 0).cast<T>() * dba +
                      J.block<3, 3>(kImuV, 3).cast<T>() * dbg;
    const Vec3 phi = J.block<3, 3>(kImuR, 3).cast<T>() * dbg;
    const Quat gamma = pre.delta_q().cast<T>() * ExpQ(phi);

    const T dt = T(pre.sum_dt());
    const Vec3 g = pre.params().gravity_w.cast<T>();
    const Quat q_i_inv = q_i.conjugate();
    Eigen::Matrix<T, 15, 1> r;
    r.template segment<3>(kImuP) =
        q_i_inv * Vec3(p_j - p_i - v_i * dt - T(0.5) * g * dt * dt) - alpha;
    r.template segment<3>(kImuR) = LogQ(Quat(gamma.conjugate() * q_i_inv * q_j));
    r.template segment<3>(kImuV) = q_i_inv * Vec3(v_j - v_i - g * dt) - beta;
    r.template segment<3>(kImuBa) = ba_j - ba_i;
    r.template segment<3>(kImuBg) = bg_j - bg_i;
    // U (double, upper triangular) times r (T) without casting U to T.
    const Eigen::Matrix<double, 15, 15>& U = pre.sqrt_information();
    for (int row = 0; row < 15; ++row) {
      T acc = U(row, row) * r[row];
      for (int col = row + 1; col < 15; ++col) acc += U(row, col) * r[col];
      residual[row] = acc;
    }
    return true;
  }

  static ceres::CostFunction* Create(std::shared_ptr<const ImuPreintegration> pre) {
    return new ceres::AutoDiffCostFunction<ImuResidual, 15, 7, 9, 7, 9>(
        new ImuResidual(std::move(pre)));
  }

 private:
  std::shared_ptr<const ImuPreintegration> pre_;
};

// Analytic IMU factor. Evaluate is const and thread-safe; it never re-propagates.
class ImuFactor : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  explicit ImuFactor(std::shared_ptr<const ImuPreintegration> pre)
      : pre_(imu_factor_detail::RequireFinalized(std::move(pre))) {}

  static ceres::CostFunction* Create(std::shared_ptr<const ImuPreintegration> pre) {
    return new ImuFactor(std::move(pre));
  }

  const ImuPreintegration& preintegration() const { return *pre_; }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    using Vec3 = Eigen::Vector3d;
    using Mat3 = Eigen::Matrix3d;
    using Quat = Eigen::Quaterniond;
    const double* pose_i = parameters[0];
    const double* sb_i = parameters[1];
    const double* pose_j = parameters[2];
    const double* sb_j = parameters[3];
    const Eigen::Map<const Vec3> p_i(pose_i), p_j(pose_j);
    const Eigen::Map<const Vec3> v_i(sb_i), ba_i(sb_i + 3), bg_i(sb_i + 6);
    const Eigen::Map<const Vec3> v_j(sb_j), ba_j(sb_j + 3), bg_j(sb_j + 6);
    Quat q_i(Eigen::Map<const Quat>(pose_i + 3));
    Quat q_j(Eigen::Map<const Quat>(pose_j + 3));
    const double n_i = q_i.norm(), n_j = q_j.norm();
    if (!(n_i > 0.0) || !(n_j > 0.0) || !std::isfinite(n_i) || !std::isfinite(n_j)) return false;
    q_i.coeffs() /= n_i;
    q_j.coeffs() /= n_j;

    const ImuPreintegration& pre = *pre_;
    const auto& J = pre.bias_jacobian();  // rows [p θ v], columns [ba bg]
    const auto J_p_ba = J.block<3, 3>(kImuP, 0);
    const auto J_p_bg = J.block<3, 3>(kImuP, 3);
    const auto J_r_bg = J.block<3, 3>(kImuR, 3);
    const auto J_v_ba = J.block<3, 3>(kImuV, 0);
    const auto J_v_bg = J.block<3, 3>(kImuV, 3);
    const Vec3 dba = ba_i - pre.ba_lin();
    const Vec3 dbg = bg_i - pre.bg_lin();
    const Vec3 alpha = pre.delta_p() + J_p_ba * dba + J_p_bg * dbg;
    const Vec3 beta = pre.delta_v() + J_v_ba * dba + J_v_bg * dbg;
    const Vec3 phi = J_r_bg * dbg;
    const Quat gamma = pre.delta_q() * ExpQ(phi);

    const double dt = pre.sum_dt();
    const Vec3& g = pre.params().gravity_w;
    const Mat3 Rt_i = q_i.toRotationMatrix().transpose();
    const Quat E = gamma.conjugate() * q_i.conjugate() * q_j;
    const Vec3 y_p = Rt_i * (p_j - p_i - v_i * dt - 0.5 * dt * dt * g);
    const Vec3 y_v = Rt_i * (v_j - v_i - dt * g);

    Eigen::Matrix<double, 15, 1> r;
    r.segment<3>(kImuP) = y_p - alpha;
    r.segment<3>(kImuR) = LogQ(E);
    r.segment<3>(kImuV) = y_v - beta;
    r.segment<3>(kImuBa) = ba_j - ba_i;
    r.segment<3>(kImuBg) = bg_j - bg_i;
    const Eigen::Matrix<double, 15, 15>& U = pre.sqrt_information();
    Eigen::Map<Eigen::Matrix<double, 15, 1>> res(residuals);
    res.noalias() = U * r;

    if (jacobians == nullptr) return true;
    const Mat3 Jr_inv = RightJacobianInverse(r.segment<3>(kImuR));
    // Whitened Jacobians U·D are formed block by block: U is upper triangular
    // and D (the raw tangent Jacobian) is sparse, so U(a,b)·D(b,·) is skipped
    // wherever either factor is zero. Uab below is U's 3x3 block (a, b).
    const auto U00 = U.block<3, 3>(0, 0);

    using Jac7 = Eigen::Matrix<double, 15, 7, Eigen::RowMajor>;
    using Jac9 = Eigen::Matrix<double, 15, 9, Eigen::RowMajor>;
    if (jacobians[0] != nullptr) {
      // D = [-Rt_i, [y_p]x; 0, -Jr^-1 R_j^T R_i; 0, [y_v]x; 0, 0; 0, 0].
      const Mat3 D_r_r = -Jr_inv * (q_j.conjugate() * q_i).toRotationMatrix();
      Eigen::Matrix<double, 9, 3> W_rot;
      W_rot.noalias() = U.block<9, 3>(0, kImuV) * Skew(y_v);
      W_rot.topRows<6>().noalias() += U.block<6, 3>(0, kImuR) * D_r_r;
      W_rot.topRows<3>().noalias() += U00 * Skew(y_p);
      Eigen::Map<Jac7> out(jacobians[0]);
      std::fill_n(jacobians[0], 15 * 7, 0.0);  // faster than setZero() on an unaligned Map
      out.block<3, 3>(0, 0).noalias() = -U00 * Rt_i;
      // The 1/|q| makes it the exact ambient derivative of r(q/|q|) off the unit sphere too.
      out.block<9, 4>(0, 3).noalias() = W_rot * (RightTangentToAmbient(q_i) / n_i);
    }
    if (jacobians[1] != nullptr) {
      // v_i column: U · [-dt Rt_i; 0; -Rt_i; 0; 0]. Bias columns: the cached
      // constant part plus the r_θ row, U(·, θ) · (-Jr^-1 E^T Jr(φ) J_θ,bg).
      const Eigen::Matrix<double, 9, 3> C = U.block<9, 3>(0, kImuV) + dt * U.block<9, 3>(0, kImuP);
      const Mat3 D_r_bg =
          -Jr_inv * E.toRotationMatrix().transpose() * RightJacobian(phi) * J_r_bg;
      Eigen::Map<Jac9> out(jacobians[1]);
      out.block<9, 3>(0, 0).noalias() = -C * Rt_i;
      out.block<6, 3>(9, 0).setZero();
      out.rightCols<6>() = pre.whitened_bias_jacobian();
      out.block<6, 3>(0, 6).noalias() += U.block<6, 3>(0, kImuR) * D_r_bg;
    }
    if (jacobians[2] != nullptr) {
      // D = [Rt_i, 0; 0, Jr^-1] on the position and rotation rows.
      Eigen::Map<Jac7> out(jacobians[2]);
      std::fill_n(jacobians[2], 15 * 7, 0.0);
      out.block<3, 3>(0, 0).noalias() = U00 * Rt_i;
      const Eigen::Matrix<double, 6, 3> W_rot = U.block<6, 3>(0, kImuR) * Jr_inv;
      out.block<6, 4>(0, 3).noalias() = W_rot * (RightTangentToAmbient(q_j) / n_j);
    }
    if (jacobians[3] != nullptr) {
      // D = [Rt_i 0 0; 0 I 0; 0 0 I] on rows v, ba, bg.
      Eigen::Map<Jac9> out(jacobians[3]);
      out.leftCols<3>().setZero();
      out.block<9, 3>(0, 0).noalias() = U.block<9, 3>(0, kImuV) * Rt_i;
      out.middleCols<3>(3) = U.middleCols<3>(kImuBa);
      out.rightCols<3>() = U.middleCols<3>(kImuBg);
    }
    return true;
  }

 private:
  std::shared_ptr<const ImuPreintegration> pre_;
};

}  // namespace mdevio
