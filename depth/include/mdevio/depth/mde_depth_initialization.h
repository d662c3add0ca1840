// MDE-assisted depth initialization, MDI (paper section 3.4, eq. 3): a feature that triangulation
// cannot place yet (too few observations, too little parallax) takes its inverse depth from the
// aligned network at once, if that depth predicts where the feature was seen in another window
// frame to within tau pixels.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mdevio::depth {

// || pi(T_cj_ca (p_a / lambda)) - p_j || in pixels (normalized-plane distance times focal_px):
// the predicted reprojection error of eq. 3. p_a, p_j: normalized (x, y, 1) in the anchor camera
// a and camera j. +infinity when the point lands at or behind camera j (depth <= min_depth_m) or
// lambda is not positive and finite.
double MdiReprojectionErrorPx(const Eigen::Vector3d& p_a, double lambda,
                              const Eigen::Isometry3d& T_cj_ca, const Eigen::Vector3d& p_j,
                              double focal_px, double min_depth_m);

}  // namespace mdevio::depth
