// Inverse-depth reprojection with the camera-IMU time offset as a state
// (blocks pose_i [7], pose_j [7], T_b_c [7], lambda [1], td [1] in seconds).
//
// Time convention: t_imu = t_cam + td. A frame's pose state sits at
// t_cam + td_meas, where td_meas is the offset estimate in use when that
// frame's features were stored. With the current estimate td, the image was
// really taken (td - td_meas) seconds after the pose state, so the feature,
// moving across the image at vel (normalized units per second, e.g. from the
// tracker's frame-to-frame flow), is moved back to the pose state's instant:
//   pts_corrected = pts - (td - td_meas) · vel
// for both observations, each with its own td_meas and vel. Everything else
// is the plain ReprojectionFactor (reprojection_factor.h: residual, weighting,
// chart, failure cases). At td == td_i == td_j the two factors agree exactly.
//
// d r / d td = d r / d p_ci · (-[vel_i; 0] / lambda) + sqrt_info · vel_j.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include "mdevio/factors/reprojection_factor.h"

namespace mdevio {

// One feature observation with what the time-offset correction needs.
struct TimedObservation {
  Eigen::Vector2d pts;  // normalized coordinates at the image timestamp
  Eigen::Vector2d vel;  // image velocity, normalized units per second
  double td_meas = 0.0; // offset estimate (s) when the observation was stored
};

namespace reprojection_detail {
inline void CheckTimedObservation(const TimedObservation& o, const char* name) {
  if (!o.pts.allFinite() || !o.vel.allFinite() || !std::isfinite(o.td_meas))
    throw std::invalid_argument(std::string("reprojection td factor: observation ") + name +
                                " has a non-finite pts, vel or td_meas");
}
}  // namespace reprojection_detail

// Scalar-templated residual for ceres::AutoDiffCostFunction<.., 2, 7, 7, 7, 1, 1>.
class ReprojectionTdResidual {
 public:
  ReprojectionTdResidual(const TimedObservation& obs_i, const TimedObservation& obs_j,
                         const ReprojectionParams& params = {})
      : obs_i_(obs_i),
        obs_j_(obs_j),
        sqrt_info_(ReprojectionSqrtInfo(params)),
        min_depth_m_(params.min_depth_m) {
    reprojection_detail::CheckTimedObservation(obs_i, "i");
    reprojection_detail::CheckTimedObservation(obs_j, "j");
  }

  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* T_b_c, const T* inv_depth,
                  const T* td, T* residual) const {
    using std::isfinite;
    const T lambda = inv_depth[0];
    if (!(lambda > T(0)) || !isfinite(lambda) || !isfinite(td[0])) return false;
    const T dt_i = td[0] - T(obs_i_.td_meas);
    const T dt_j = td[0] - T(obs_j_.td_meas);
    const Eigen::Matrix<T, 3, 1> p_ci((T(obs_i_.pts.x()) - dt_i * T(obs_i_.vel.x())) / lambda,
                                      (T(obs_i_.pts.y()) - dt_i * T(obs_i_.vel.y())) / lambda,
                                      T(1) / lambda);
    const Eigen::Matrix<T, 2, 1> pts_j(T(obs_j_.pts.x()) - dt_j * T(obs_j_.vel.x()),
                                       T(obs_j_.pts.y()) - dt_j * T(obs_j_.vel.y()));
    return reprojection_detail::ReprojectResidual(pose_i, pose_j, T_b_c, p_ci, pts_j, sqrt_info_,
                                                  min_depth_m_, residual);
  }

  static ceres::CostFunction* Create(const TimedObservation& obs_i, const TimedObservation& obs_j,
                                     const ReprojectionParams& params = {}) {
    return new ceres::AutoDiffCostFunction<ReprojectionTdResidual, 2, 7, 7, 7, 1, 1>(
        new ReprojectionTdResidual(obs_i, obs_j, params));
  }

 private:
  TimedObservation obs_i_, obs_j_;
  double sqrt_info_;
  double min_depth_m_;
};

// Analytic version of the same residual.
class ReprojectionTdFactor : public ceres::SizedCostFunction<2, 7, 7, 7, 1, 1> {
 public:
  ReprojectionTdFactor(const TimedObservation& obs_i, const TimedObservation& obs_j,
                       const ReprojectionParams& params = {})
      : obs_i_(obs_i),
        obs_j_(obs_j),
        sqrt_info_(ReprojectionSqrtInfo(params)),
        min_depth_m_(params.min_depth_m) {
    reprojection_detail::CheckTimedObservation(obs_i, "i");
    reprojection_detail::CheckTimedObservation(obs_j, "j");
  }

  static ceres::CostFunction* Create(const TimedObservation& obs_i, const TimedObservation& obs_j,
                                     const ReprojectionParams& params = {}) {
    return new ReprojectionTdFactor(obs_i, obs_j, params);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double lambda = parameters[3][0];
    const double td = parameters[4][0];
    if (!(lambda > 0.0) || !std::isfinite(lambda) || !std::isfinite(td)) return false;
    const double inv_lambda = 1.0 / lambda;
    const Eigen::Vector2d pts_i = obs_i_.pts - (td - obs_i_.td_meas) * obs_i_.vel;
    const Eigen::Vector2d pts_j = obs_j_.pts - (td - obs_j_.td_meas) * obs_j_.vel;
    const Eigen::Vector3d p_ci(pts_i.x() * inv_lambda, pts_i.y() * inv_lambda, inv_lambda);
    double* J_i = jacobians ? jacobians[0] : nullptr;
    double* J_j = jacobians ? jacobians[1] : nullptr;
    double* J_ex = jacobians ? jacobians[2] : nullptr;
    double* J_lambda = jacobians ? jacobians[3] : nullptr;
    double* J_td = jacobians ? jacobians[4] : nullptr;
    Eigen::Matrix<double, 2, 3> d_r_d_p_ci;
    if (!reprojection_detail::ReprojectWithJacobians(
            parameters[0], parameters[1], parameters[2], p_ci, pts_j, sqrt_info_, min_depth_m_,
            residuals, J_i, J_j, J_ex, (J_lambda || J_td) ? &d_r_d_p_ci : nullptr))
      return false;
    if (J_lambda) {
      Eigen::Map<Eigen::Vector2d> J(J_lambda);
      J = -(d_r_d_p_ci * p_ci) * inv_lambda;
    }
    if (J_td) {
      // p_ci moves with -vel_i / lambda; the target pts_j moves with -vel_j.
      Eigen::Map<Eigen::Vector2d> J(J_td);
      J = -(d_r_d_p_ci.leftCols<2>() * obs_i_.vel) * inv_lambda + sqrt_info_ * obs_j_.vel;
    }
    return true;
  }

  double sqrt_info() const { return sqrt_info_; }

 private:
  TimedObservation obs_i_, obs_j_;
  double sqrt_info_;
  double min_depth_m_;
};

}  // namespace mdevio
