// The manifold of the VINS-Mono 7-parameter pose block [px py pz qx qy qz qw].
//
// Use it for pose and camera-IMU extrinsic blocks:
//   problem.SetManifold(pose, new mdevio::PoseManifold);
// The factors in this folder return exact ambient Jacobians (see so3.h), so
// any correct manifold works; this is the one the project's estimator uses.
// Note for VINS-Mono users: its PoseLocalParameterization returns a constant
// [I6; 0] Jacobian and expects factors to fake it back; replace it with this.
#pragma once

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

namespace mdevio {

using PoseManifold =
    ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

}  // namespace mdevio
