#include "mdevio/depth/mde_depth_initialization.h"

#include <cmath>
#include <limits>

namespace mdevio::depth {

double MdiReprojectionErrorPx(const Eigen::Vector3d& p_a, double lambda,
                              const Eigen::Isometry3d& T_cj_ca, const Eigen::Vector3d& p_j,
                              double focal_px, double min_depth_m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!(lambda > 0.0) || !std::isfinite(lambda)) return kInf;
  const Eigen::Vector3d X_j = T_cj_ca * (p_a / lambda);
  if (!(X_j.z() > min_depth_m) || !X_j.allFinite()) return kInf;
  return focal_px * (X_j.head<2>() / X_j.z() - p_j.head<2>()).norm();
}

}  // namespace mdevio::depth
