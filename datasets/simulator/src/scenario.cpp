#include "mdevio/simulator/scenario.h"

namespace mdevio::sim {

Eigen::Isometry3d EurocCam0Extrinsic() {
  Eigen::Matrix4d T;
  T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,  //
      0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,       //
      -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,   //
      0.0, 0.0, 0.0, 1.0;
  // The published matrix is orthonormal to ~1e-9 only; re-orthonormalize so that
  // rotations composed with it stay exact.
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(T.block<3, 3>(0, 0)).normalized().toRotationMatrix();
  out.translation() = T.block<3, 1>(0, 3);
  return out;
}

}  // namespace mdevio::sim
