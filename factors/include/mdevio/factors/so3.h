// SO(3) helpers shared by every factor: skew, exponential and logarithm maps,
// right Jacobians, and the lift of tangent-space Jacobians to the ambient
// quaternion coordinates that Ceres expects from a SizedCostFunction.
//
// Project-wide chart (stated once, used everywhere):
//   rotations are perturbed on the right, R(q ⊞ δθ) = R(q) · Exp(δθ),
//   i.e. δθ lives in the body frame, as in the VINS-Mono derivations.
//
// Ceres asks a cost function for Jacobians with respect to the *ambient*
// parameters (the 4 quaternion coefficients x, y, z, w) and multiplies them by
// the block's Manifold::PlusJacobian itself. Every residual in factors/ is a
// function of the rotation only, i.e. of q/|q|, so its exact ambient
// derivative at a unit q has no radial part and is recovered from the tangent
// Jacobian by J_ambient = J_tangent · RightTangentToAmbient(q) (see below).
// This is an exact derivative, not VINS-Mono's "[I 0]" trick, so the factors
// are correct under any valid quaternion manifold (Ceres'
// EigenQuaternionManifold, a ProductManifold for poses, or a custom one).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mdevio {

template <typename T>
inline Eigen::Matrix<T, 3, 3> Skew(const Eigen::Matrix<T, 3, 1>& v) {
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -v.z(), v.y(),  //
      v.z(), T(0), -v.x(),   //
      -v.y(), v.x(), T(0);
  return m;
}

// Exp: R^3 -> S^3 (unit quaternion). Small-angle branch keeps Jets finite at 0.
template <typename T>
inline Eigen::Quaternion<T> ExpQ(const Eigen::Matrix<T, 3, 1>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = phi.squaredNorm();
  if (theta2 < T(1e-12)) {
    // Second-order Taylor expansion; renormalized so the result stays unit.
    Eigen::Quaternion<T> q(T(1) - theta2 / T(8), phi.x() / T(2), phi.y() / T(2),
                           phi.z() / T(2));
    q.normalize();
    return q;
  }
  const T theta = sqrt(theta2);
  const T half = theta / T(2);
  const T k = sin(half) / theta;
  return Eigen::Quaternion<T>(cos(half), k * phi.x(), k * phi.y(), k * phi.z());
}

// Log: S^3 -> R^3, the inverse of ExpQ, with the angle in [0, pi].
template <typename T>
inline Eigen::Matrix<T, 3, 1> LogQ(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  // q and -q are the same rotation; pick w >= 0 so the angle is at most pi.
  const Eigen::Quaternion<T> q =
      q_in.w() < T(0) ? Eigen::Quaternion<T>(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z())
                      : q_in;
  const Eigen::Matrix<T, 3, 1> v = q.vec();
  const T s2 = v.squaredNorm();
  if (s2 < T(1e-12)) {
    // theta ≈ 2 s, and theta / s ≈ 2 / w (1 + s^2 / (3 w^2)).
    return (T(2) / q.w()) * (T(1) + s2 / (T(3) * q.w() * q.w())) * v;
  }
  const T s = sqrt(s2);
  const T theta = T(2) * atan2(s, q.w());
  return (theta / s) * v;
}

// Right Jacobian of SO(3): Exp(phi + d) ≈ Exp(phi) Exp(Jr(phi) d).
inline Eigen::Matrix3d RightJacobian(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = Skew(phi);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / theta2 * W +
         (theta - std::sin(theta)) / (theta2 * theta) * W * W;
}

// Inverse right Jacobian: Log(Exp(phi) Exp(d)) ≈ phi + JrInv(phi) d.
inline Eigen::Matrix3d RightJacobianInverse(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = Skew(phi);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double theta = std::sqrt(theta2);
  const double coeff =
      1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() + 0.5 * W + coeff * W * W;
}

// d(q ⊗ Exp(δθ))/dδθ at δθ = 0, in Eigen memory order (x, y, z, w): 4x3.
inline Eigen::Matrix<double, 4, 3> RightPlusJacobian(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 4, 3> P;
  P.topRows<3>() = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + Skew(Eigen::Vector3d(q.vec())));
  P.bottomRows<1>() = -0.5 * q.vec().transpose();
  return P;
}

// L(q) = 4 P(q)^T (3x4). For a unit q, P^T P = I/4, so J_tangent · L(q) is the
// exact ambient Jacobian of a residual that depends on q/|q| only, and
// (J_tangent · L(q)) · P'(q) = J_tangent · (tangent map of P') for any manifold P'.
inline Eigen::Matrix<double, 3, 4> RightTangentToAmbient(const Eigen::Quaterniond& q) {
  return 4.0 * RightPlusJacobian(q).transpose();
}

}  // namespace mdevio
