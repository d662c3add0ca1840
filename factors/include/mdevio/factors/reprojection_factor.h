// Reprojection of a feature parameterized by its inverse depth in the anchor
// camera frame (the visual term r_C of paper eq. 1 / eq. 7).
//
// Blocks (VINS-Mono layout): pose_i [7] = T_w_bi, pose_j [7] = T_w_bj,
// extrinsic [7] = T_b_c, inverse depth [1] = lambda = 1 / z in camera i.
// The feature is observed at normalized coordinates pts_i (camera i, anchor)
// and pts_j (camera j):
//   p_ci = [pts_i; 1] / lambda
//   p_cj = T_b_c^-1 · T_w_bj^-1 · T_w_bi · T_b_c · p_ci
//   r    = sqrt_info · (p_cj.xy / p_cj.z - pts_j),  sqrt_info = f / sigma_px.
//
// Why the normalized image plane and not the unit sphere: the datasets and
// cameras this project targets are pinhole with at most ~90 deg field of view,
// where isotropic pixel noise stays isotropic (to first order) on the plane, so
// one scalar weight f / sigma is the right information; the plane residual is
// 2-D and cheaper to differentiate than a sphere's tangent-basis residual, and
// it is what VINS-Mono uses by default, so weights transfer unchanged
// (f = 460 px, sigma = 1.5 px). For fisheye lenses (> ~120 deg) a sphere
// residual would be the better choice; this factor is not meant for those.
//
// Chart: rotations perturbed on the right, R ⊞ δθ = R · Exp(δθ) (see so3.h).
// Jacobians are exact ambient derivatives (w.r.t. px py pz qx qy qz qw), valid
// for any quaternion manifold; use mdevio::PoseManifold on pose and extrinsic.
// The residual depends on q / |q| only (rotation matrices are built with the
// 2 / |q|^2 scaling), so the ambient Jacobian is exact even off the unit sphere.
//
// Evaluate returns false when lambda <= 0 or is non-finite, when the point lies
// behind camera j (z <= min_depth_m), or when any input is non-finite. At a
// trial point Ceres then rejects the step; at the starting point it abandons the
// whole solve, so a caller must drop such residuals before solving (the
// backend's estimator does, with the same min_depth_m).
//
// Example:
//   mdevio::ReprojectionParams params;  // focal 460 px, sigma 1.5 px
//   problem.AddResidualBlock(
//       mdevio::ReprojectionFactor::Create(pts_i, pts_j, params), loss,
//       pose[i], pose[j], T_b_c, &inv_depth[k]);
//   problem.SetManifold(pose[i], new mdevio::PoseManifold);  // etc.
// Pitfall: pts_* are normalized (undistorted) coordinates, not pixels.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include "mdevio/factors/so3.h"

namespace mdevio {

// A point closer than this to a camera's image plane counts as behind it: nearer than any
// scene a VIO tracks, and far enough from z = 0 that projections stay well conditioned.
inline constexpr double kDefaultMinDepthM = 0.1;

// How a reprojection residual is weighted and when a point counts as behind.
struct ReprojectionParams {
  double focal_length_px = 460.0;          // converts the normalized plane to pixels
  double pixel_sigma_px = 1.5;             // feature position noise, 1 sigma
  double min_depth_m = kDefaultMinDepthM;  // z in camera j at or below this is "behind"
};

// sqrt_info = f / sigma (the information is isotropic on the plane).
inline double ReprojectionSqrtInfo(const ReprojectionParams& p) {
  if (!(p.focal_length_px > 0.0) || !std::isfinite(p.focal_length_px))
    throw std::invalid_argument("ReprojectionParams.focal_length_px must be finite and > 0, got " +
                                std::to_string(p.focal_length_px));
  if (!(p.pixel_sigma_px > 0.0) || !std::isfinite(p.pixel_sigma_px))
    throw std::invalid_argument("ReprojectionParams.pixel_sigma_px must be finite and > 0, got " +
                                std::to_string(p.pixel_sigma_px));
  if (!(p.min_depth_m >= 0.0) || !std::isfinite(p.min_depth_m))
    throw std::invalid_argument("ReprojectionParams.min_depth_m must be finite and >= 0, got " +
                                std::to_string(p.min_depth_m));
  return p.focal_length_px / p.pixel_sigma_px;
}

namespace reprojection_detail {

inline void CheckObservation(const Eigen::Vector2d& pts, const char* name) {
  if (!pts.allFinite())
    throw std::invalid_argument(std::string("reprojection factor: observation ") + name +
                                " is not finite");
}

// Rotation matrix of q / |q| from Eigen-ordered storage (x, y, z, w); the
// 2 / |q|^2 factor makes it exact for non-unit q, so Jets see the same
// function the analytic Jacobians differentiate.
template <typename T>
inline Eigen::Matrix<T, 3, 3> RotationOfQuaternion(const T* q, const T& squared_norm) {
  const T s = T(2) / squared_norm;
  const T x = q[0], y = q[1], z = q[2], w = q[3];
  const T xx = s * x * x, yy = s * y * y, zz = s * z * z;
  const T xy = s * x * y, xz = s * x * z, yz = s * y * z;
  const T wx = s * w * x, wy = s * w * y, wz = s * w * z;
  Eigen::Matrix<T, 3, 3> R;
  R << T(1) - yy - zz, xy - wz, xz + wy,  //
      xy + wz, T(1) - xx - zz, yz - wx,   //
      xz - wy, yz + wx, T(1) - xx - yy;
  return R;
}

template <typename T>
inline T SquaredNorm4(const T* q) {
  return q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
}

// The shared residual, scalar-templated for AutoDiff: point p_ci in camera i
// moved to camera j and compared to pts_j on the normalized plane.
template <typename T>
inline bool ReprojectResidual(const T* pose_i, const T* pose_j, const T* T_b_c,
                              const Eigen::Matrix<T, 3, 1>& p_ci,
                              const Eigen::Matrix<T, 2, 1>& pts_j, double sqrt_info,
                              double min_depth_m, T* residual) {
  using std::isfinite;
  const T n_i = SquaredNorm4(pose_i + 3), n_j = SquaredNorm4(pose_j + 3),
          n_bc = SquaredNorm4(T_b_c + 3);
  if (!(n_i > T(1e-12)) || !(n_j > T(1e-12)) || !(n_bc > T(1e-12))) return false;
  const Eigen::Matrix<T, 3, 3> R_w_bi = RotationOfQuaternion(pose_i + 3, n_i);
  const Eigen::Matrix<T, 3, 3> R_w_bj = RotationOfQuaternion(pose_j + 3, n_j);
  const Eigen::Matrix<T, 3, 3> R_b_c = RotationOfQuaternion(T_b_c + 3, n_bc);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_w_bi(pose_i), p_w_bj(pose_j), p_b_c(T_b_c);

  const Eigen::Matrix<T, 3, 1> p_bi = R_b_c * p_ci + p_b_c;
  const Eigen::Matrix<T, 3, 1> p_w = R_w_bi * p_bi + p_w_bi;
  const Eigen::Matrix<T, 3, 1> p_bj = R_w_bj.transpose() * (p_w - p_w_bj);
  const Eigen::Matrix<T, 3, 1> p_cj = R_b_c.transpose() * (p_bj - p_b_c);
  if (!(p_cj.z() > T(min_depth_m))) return false;  // behind camera j (or NaN)
  residual[0] = T(sqrt_info) * (p_cj.x() / p_cj.z() - pts_j.x());
  residual[1] = T(sqrt_info) * (p_cj.y() / p_cj.z() - pts_j.y());
  return isfinite(residual[0]) && isfinite(residual[1]);
}

// Row a of the result is M_a × p, i.e. M · [p]x.
inline Eigen::Matrix<double, 2, 3> RowsCross(const Eigen::Matrix<double, 2, 3>& M,
                                             const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 2, 3> out;
  out.row(0) = M.row(0).transpose().cross(p).transpose();
  out.row(1) = M.row(1).transpose().cross(p).transpose();
  return out;
}

// Writes sign · J_theta · RightTangentToAmbient(q) / |q|^2 into columns 3..6
// of a row-major 2x7 block: the exact ambient Jacobian of a function of q/|q|
// (so3.h). Expanded, 4 P(q)^T = 2 [w I - [v]x | -v], so each row j maps to
// (2 / |q|^2) [w j - j × v, -j · v]; written out to skip the 3x4 temporary.
inline void LiftRotationRows(const Eigen::Matrix<double, 2, 3>& J_theta, double sign,
                             const double* q, double squared_norm, double* J_row_major_2x7) {
  const Eigen::Map<const Eigen::Vector3d> vec(q);
  const double k = sign * 2.0 / squared_norm;
  for (int a = 0; a < 2; ++a) {
    const Eigen::Vector3d j = J_theta.row(a).transpose();
    double* row = J_row_major_2x7 + 7 * a + 3;
    Eigen::Map<Eigen::Vector3d> out(row);
    out = k * (q[3] * j - j.cross(vec));
    row[3] = -k * j.dot(vec);
  }
}

// Residual and analytic Jacobians (ambient, row-major, any may be null) for
// pose_i, pose_j and T_b_c, plus d r / d p_ci (null if not needed), which the
// callers chain into the inverse-depth and time-offset blocks.
inline bool ReprojectWithJacobians(const double* pose_i, const double* pose_j, const double* T_b_c,
                                   const Eigen::Vector3d& p_ci, const Eigen::Vector2d& pts_j,
                                   double sqrt_info, double min_depth_m, double* residual,
                                   double* J_pose_i, double* J_pose_j, double* J_T_b_c,
                                   Eigen::Matrix<double, 2, 3>* d_r_d_p_ci) {
  using Mat23 = Eigen::Matrix<double, 2, 3>;
  using Mat27 = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
  const double n_i = SquaredNorm4(pose_i + 3), n_j = SquaredNorm4(pose_j + 3),
               n_bc = SquaredNorm4(T_b_c + 3);
  if (!(n_i > 1e-12) || !(n_j > 1e-12) || !(n_bc > 1e-12)) return false;
  // Each rotation matrix is built once and reused by every product below.
  const Eigen::Matrix3d R_w_bi = RotationOfQuaternion(pose_i + 3, n_i);
  const Eigen::Matrix3d R_w_bj = RotationOfQuaternion(pose_j + 3, n_j);
  const Eigen::Matrix3d R_b_c = RotationOfQuaternion(T_b_c + 3, n_bc);
  const Eigen::Map<const Eigen::Vector3d> p_w_bi(pose_i), p_w_bj(pose_j), p_b_c(T_b_c);

  const Eigen::Vector3d p_bi = R_b_c * p_ci + p_b_c;
  const Eigen::Vector3d p_w = R_w_bi * p_bi + p_w_bi;
  // Named differences: GCC then keeps the small products inline.
  const Eigen::Vector3d d_w = p_w - p_w_bj;
  const Eigen::Vector3d p_bj = R_w_bj.transpose() * d_w;
  const Eigen::Vector3d d_bj = p_bj - p_b_c;
  const Eigen::Vector3d p_cj = R_b_c.transpose() * d_bj;
  const double z = p_cj.z();
  if (!(z > min_depth_m)) return false;  // behind camera j (or NaN)
  const double inv_z = 1.0 / z;
  const double u = p_cj.x() * inv_z, v = p_cj.y() * inv_z;
  residual[0] = sqrt_info * (u - pts_j.x());
  residual[1] = sqrt_info * (v - pts_j.y());
  if (!std::isfinite(residual[0]) || !std::isfinite(residual[1])) return false;
  if (!J_pose_i && !J_pose_j && !J_T_b_c && !d_r_d_p_ci) return true;

  // G = d r / d p_cj = s_z [1 0 -u; 0 1 -v], then pulled back one frame at a
  // time as 2x3 row blocks (cheaper than chaining 3x3 matrices).
  const double s_z = sqrt_info * inv_z;
  Mat23 G;
  G << s_z, 0.0, -s_z * u,  //
      0.0, s_z, -s_z * v;
  Mat23 G_bj;  // d r / d p_bj = G R_b_c^T, using the zeros of G
  G_bj.row(0) = s_z * (R_b_c.col(0) - u * R_b_c.col(2)).transpose();
  G_bj.row(1) = s_z * (R_b_c.col(1) - v * R_b_c.col(2)).transpose();
  Mat23 G_w;  // d r / d p_w
  G_w.noalias() = G_bj * R_w_bj.transpose();
  const bool need_bi = J_pose_i || J_T_b_c || d_r_d_p_ci;
  Mat23 G_bi;  // d r / d p_bi
  if (need_bi) G_bi.noalias() = G_w * R_w_bi;

  if (J_pose_i) {
    Eigen::Map<Mat27> J(J_pose_i);
    J.leftCols<3>() = G_w;
    // d p_w / dθ_i = -R_w_bi [p_bi]x, so row a is -(G_bi_a × p_bi).
    LiftRotationRows(RowsCross(G_bi, p_bi), -1.0, pose_i + 3, n_i, J_pose_i);
  }
  if (J_pose_j) {
    Eigen::Map<Mat27> J(J_pose_j);
    J.leftCols<3>() = -G_w;
    // d p_bj / dθ_j = [p_bj]x
    LiftRotationRows(RowsCross(G_bj, p_bj), 1.0, pose_j + 3, n_j, J_pose_j);
  }
  if (J_T_b_c || d_r_d_p_ci) {
    Mat23 G_ci;  // d r / d p_ci
    G_ci.noalias() = G_bi * R_b_c;
    if (J_T_b_c) {
      Eigen::Map<Mat27> J(J_T_b_c);
      // p_b_c enters p_bi (+I) and p_cj (-R_b_c^T).
      J.leftCols<3>() = G_bi - G_bj;
      // R_b_c enters p_bi (-R_b_c [p_ci]x) and p_cj ([p_cj]x).
      LiftRotationRows(RowsCross(G, p_cj) - RowsCross(G_ci, p_ci), 1.0, T_b_c + 3, n_bc,
                       J_T_b_c);
    }
    if (d_r_d_p_ci) *d_r_d_p_ci = G_ci;
  }
  return true;
}

}  // namespace reprojection_detail

// Scalar-templated residual for ceres::AutoDiffCostFunction<.., 2, 7, 7, 7, 1>.
class ReprojectionResidual {
 public:
  ReprojectionResidual(const Eigen::Vector2d& pts_i, const Eigen::Vector2d& pts_j,
                       const ReprojectionParams& params = {})
      : pts_i_(pts_i),
        pts_j_(pts_j),
        sqrt_info_(ReprojectionSqrtInfo(params)),
        min_depth_m_(params.min_depth_m) {
    reprojection_detail::CheckObservation(pts_i, "pts_i");
    reprojection_detail::CheckObservation(pts_j, "pts_j");
  }

  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* T_b_c, const T* inv_depth,
                  T* residual) const {
    using std::isfinite;
    const T lambda = inv_depth[0];
    if (!(lambda > T(0)) || !isfinite(lambda)) return false;
    const Eigen::Matrix<T, 3, 1> p_ci(T(pts_i_.x()) / lambda, T(pts_i_.y()) / lambda,
                                      T(1) / lambda);
    return reprojection_detail::ReprojectResidual(pose_i, pose_j, T_b_c, p_ci,
                                                  Eigen::Matrix<T, 2, 1>(pts_j_.cast<T>()),
                                                  sqrt_info_, min_depth_m_, residual);
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& pts_i, const Eigen::Vector2d& pts_j,
                                     const ReprojectionParams& params = {}) {
    return new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 7, 7, 7, 1>(
        new ReprojectionResidual(pts_i, pts_j, params));
  }

 private:
  Eigen::Vector2d pts_i_, pts_j_;
  double sqrt_info_;
  double min_depth_m_;
};

// Analytic version of the same residual.
class ReprojectionFactor : public ceres::SizedCostFunction<2, 7, 7, 7, 1> {
 public:
  ReprojectionFactor(const Eigen::Vector2d& pts_i, const Eigen::Vector2d& pts_j,
                     const ReprojectionParams& params = {})
      : pts_i_(pts_i),
        pts_j_(pts_j),
        sqrt_info_(ReprojectionSqrtInfo(params)),
        min_depth_m_(params.min_depth_m) {
    reprojection_detail::CheckObservation(pts_i, "pts_i");
    reprojection_detail::CheckObservation(pts_j, "pts_j");
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& pts_i, const Eigen::Vector2d& pts_j,
                                     const ReprojectionParams& params = {}) {
    return new ReprojectionFactor(pts_i, pts_j, params);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double lambda = parameters[3][0];
    if (!(lambda > 0.0) || !std::isfinite(lambda)) return false;
    const double inv_lambda = 1.0 / lambda;
    const Eigen::Vector3d p_ci(pts_i_.x() * inv_lambda, pts_i_.y() * inv_lambda, inv_lambda);
    double* J_i = jacobians ? jacobians[0] : nullptr;
    double* J_j = jacobians ? jacobians[1] : nullptr;
    double* J_ex = jacobians ? jacobians[2] : nullptr;
    double* J_lambda = jacobians ? jacobians[3] : nullptr;
    Eigen::Matrix<double, 2, 3> d_r_d_p_ci;
    if (!reprojection_detail::ReprojectWithJacobians(
            parameters[0], parameters[1], parameters[2], p_ci, pts_j_, sqrt_info_, min_depth_m_,
            residuals, J_i, J_j, J_ex, J_lambda ? &d_r_d_p_ci : nullptr))
      return false;
    if (J_lambda) {
      // d p_ci / d lambda = -p_ci / lambda
      Eigen::Map<Eigen::Vector2d> J(J_lambda);
      J = -(d_r_d_p_ci * p_ci) * inv_lambda;
    }
    return true;
  }

  const Eigen::Vector2d& pts_i() const { return pts_i_; }
  const Eigen::Vector2d& pts_j() const { return pts_j_; }
  double sqrt_info() const { return sqrt_info_; }

 private:
  Eigen::Vector2d pts_i_, pts_j_;
  double sqrt_info_;
  double min_depth_m_;
};

}  // namespace mdevio
