// Configuration of how the estimator uses monocular depth (paper sections 3.3-3.6), in the
// paper's notation. One struct, passed in, validated once; docs/depth.md lists every key with its
// default and symbol. The variant switches (mdi, depth_residuals, ordinal) select the paper's
// integration variants: Baseline = all off, MDI, DR+MDI, OrC+MDI, DR+OrC+MDI.
#pragma once

#include <cstdint>

namespace mdevio::depth {

struct AffineAlignmentOptions {
  // true: every map gets its own (s, t), fitted on the features seen in that frame (inverse
  // depth in its camera) when the map is first used, the EMA running over the maps in time
  // order. false: one (s, t) for the whole window, fitted on every feature's anchor value and
  // updated once per solve (the paper's reading). Networks normalize each frame by its own
  // content, so per_frame is the default (docs/depth.md has the measurements).
  bool per_frame = true;
  // Correspondences (network value, triangulated inverse depth) needed for a fit; fewer: refuse.
  int min_correspondences = 12;
  // Only features whose rays (anchor to newest observation) span this angle take part: their
  // depth is the geometry's, not the priors' own echo (which would let (s, t) drift with them).
  double min_ray_angle_deg = 3.0;
  int ransac_iterations = 64;
  // A correspondence is an inlier when |lambda - (s d + t)| <= inlier_ratio * lambda: relative,
  // so the test means the same in a room and on a street.
  double inlier_ratio = 0.15;
  double min_inlier_fraction = 0.5;  // of the correspondences; fewer: refuse the fit
  // Refuse unless sqrt(n - 1) rho >= this, rho the rank correlation of network values and
  // inverse depths: 2 rejects about 98 % of maps unrelated to the scene (one-sided p 0.023) and
  // 0-5 % of the simulated networks' fits on textured sequences (docs/reliability.md).
  double min_rank_correlation_z = 2.0;
  double alpha = 0.2;                // EMA smoothing of (s, t), eq. 4: s_k = (1-alpha) s_k-1 + alpha s
  uint64_t seed = 7;                 // RANSAC's sampler (runs repeat bit for bit)

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct DepthPriorOptions {
  // Variant switches.
  bool mdi = false;              // MDE-assisted depth initialization (3.4)
  bool depth_residuals = false;  // r_D for gated features (3.5, eq. 5)
  bool ordinal = false;          // pair-wise ordinal hinge r_O (3.6, eq. 6)

  AffineAlignmentOptions alignment;

  // Variance gate (3.3, eq. 2): per track, the sample variance sigma^2 of its aligned
  // predictions over the window (each observation's prediction carried to the anchor camera);
  // above sigma2_thresh no prior, else w_gate = exp(-gamma sigma^2). gate false: w_gate = 1.
  bool gate = true;
  double sigma2_thresh = 4e-4;  // (1/m)^2; sigma = 0.02 1/m, where w_gate = exp(-4) = 0.018
  double gamma = 1e4;           // paper: 10^4
  int min_gate_samples = 2;     // predictions a track needs before its variance means anything

  // Weight of r_D^2 (its information on lambda, (1/m)^-2). The paper's 300 (TartanGround; 100
  // on M3ED). Applied in full it made every sequence measured worse, since the network's errors
  // are correlated across a frame; with complement_geometry (below) it only tops up what the
  // reprojections lack, and 300 no longer harms (docs/depth.md, "Weights").
  double w_D = 300.0;
  // Robustness beyond the paper (docs/depth.md): a Huber loss on the whitened r_D (0: none),
  // since a map sampled at a depth edge can be off by the whole depth step; and a feature whose
  // depth the geometry already carries (rays spanning alignment.min_ray_angle_deg) gets r_D
  // only while it agrees with it to alignment.inlier_ratio (the network has no say against a
  // well-triangulated point).
  double depth_huber = 1.0;
  bool geometric_check = true;
  // r_D adds only the information on lambda that the feature's reprojections lack: its weight
  // is w_D w_gate - I_geo (no prior when <= 0), I_geo being the whitened reprojection
  // residuals' information on lambda at the current poses. The network's error is correlated
  // across a frame, so next to a well-triangulated point it is not independent evidence (in
  // full it pulled a textured room's depths and poses toward the network, docs/depth.md);
  // where the parallax is small, I_geo is near 0 and the prior acts in full.
  bool complement_geometry = true;

  // MDI: a feature without depth takes lambda = s * max(d in 5x5) + t when its reprojection
  // error into its newest other observation is below tau_px (eq. 3).
  double tau_px = 3.0;
  // Not in the paper: MDI only for a track whose aligned predictions pass the variance gate
  // (at least min_gate_samples of them, sigma^2 <= sigma2_thresh), as r_D must. A flickering
  // network otherwise initializes features at depths its next map contradicts (docs/depth.md);
  // on by default since a user's network may flicker. false: the paper's MDI.
  bool mdi_gate = true;

  // Ordinal pairs: pixel distance < tau_dist_px, margin |d_i - d_j| > eta max(d_i, d_j), sign
  // unchanged in every window frame that saw both; hinge margin eps = eps_ratio lambda_i.
  double w_O = 10.0;  // paper: 10
  double tau_dist_px = 60.0;
  double eta = 0.05;  // paper: 0.05
  double eps_ratio = 0.02;  // paper: 0.02
  int max_ordinal_pairs = 60;       // per frame
  int max_pairs_per_feature = 3;    // spreads the pairs over the image

  bool any() const { return mdi || depth_residuals || ordinal; }
  void Validate() const;  // throws std::invalid_argument naming the field
};

}  // namespace mdevio::depth
