// The manifold of the VINS-Mono 7-parameter pose block [px py pz qx qy qz qw].
//
// Use it for pose and camera-IMU extrinsic blocks:
//   problem.SetManifold(pose, new mdevio::PoseManifold);
// The factors in this folder return exact ambient Jacobians (see so3.h), so
// any correct manifold works; this is the one the project's estimator uses.
// Its chart is Ceres' EigenQuaternionManifold: a LEFT (world-frame) rotation
// update whose tangent is HALF the rotation angle, q+ = [cos|d|, sin|d| d/|d|] q;
// the factors' Jacobian derivations and the marginalization prior use the right,
// full-angle chart of so3.h. Solutions do not depend on this; tangent-space
// quantities (ceres::Covariance, step sizes) do.
// Note for VINS-Mono users: its PoseLocalParameterization (right update q Exp(d),
// full angle) returns a constant [I6; 0] Jacobian and expects factors to fake it
// back; replace it with this for all factors at once.
#pragma once

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

namespace mdevio {

using PoseManifold =
    ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

}  // namespace mdevio
