// A simulated monocular depth network: ground-truth depth in, a relative inverse-depth map out
// that is wrong the way a lightweight affine-invariant network (DAAC, VDA) is wrong.
//
// Why: gains measured with depth priors are only credible if the priors are no better than a real
// network's (DESIGN.md, "Simulated networks"). So the output carries an unknown per-frame scale
// and shift, a smooth multiplicative distortion, bleeding across depth edges, copied image
// texture, a mild non-linearity in range, and pixel noise. The full error model, every default and
// the measured statistics are in docs/simulated_depth_networks.md.
//
// Per frame k, with u = (1/z) / r_k (scale-free) and sky u = sky_fraction m_k / r_k, m_k the
// median of 1/z over hit pixels and r_k the normalization: m_k itself for the per-frame
// ("flicker") model, a slow running geometric mean of m_k for the video ("stable") model, whose
// output therefore keeps one affine relation to inverse depth across many frames, as a video
// network's does (VDA is evaluated with one scale and shift per video):
//   u1 = GaussianBlur(Dilate(u, edge_dilation_px), edge_blur_sigma_px)        edge bleeding
//   u2 = u1 ^ gamma_k                                                          range warp
//   u3 = u2 * F_k(x, y) * (1 + texture_copy_gain * (I - BoxMean(I)) / 255)     distortion, texture
//   u4 = u3 * (1 + pixel_noise_sigma * n),  n ~ N(0, 1) iid per pixel and frame
//   out = s_k * u4 + t_k
// F_k = bicubic upsampling of exp(distortion_sigma * g_k) on a coarse grid. The hidden state
// (log s_k, t_k, gamma_k, g_k) is a unit-variance Gaussian AR(1) per component: "stable" keeps it
// with correlation exp(-1 / temporal_correlation_frames) per frame (the affine (s_k, t_k) and r_k
// with exp(-1 / affine_correlation_frames)), "flicker" redraws it.
//
// Pitfalls: Predict() is stateful (call it once per frame, in order) and not thread-safe; use one
// instance per thread. latency_s is not applied here: the prediction for the frame taken at t_k is
// usable from t_k + latency_s, which the caller (simulator, async depth worker) enforces.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace mdevio::sim {

// All parameters of a simulated network, in one place. Defaults are those of StableModel();
// docs/simulated_depth_networks.md says why each value was chosen.
struct DepthNetworkModel {
  std::string name = "stable_vda_like";
  enum class Temporal { kStable, kFlicker } temporal = Temporal::kStable;
  // Seconds from image capture to the prediction being usable (paper: VDA 44 ms, DAAC 12 ms).
  double latency_s = 0.044;

  // Smooth multiplicative distortion: std of the log-factor at the grid nodes.
  double distortion_sigma = 0.10;
  int distortion_grid_cols = 6;  // nodes across the image width (>= 2)
  int distortion_grid_rows = 4;  // nodes across the image height (>= 2)

  // Edge bleeding: near surfaces fattened by a dilation, then everything blurred.
  int edge_dilation_px = 1;         // radius of the elliptic max filter on inverse depth (0 = off)
  double edge_blur_sigma_px = 1.5;  // Gaussian blur of inverse depth (0 = off)

  // Texture copy: relative inverse-depth change per unit of high-pass intensity (I - mean) / 255.
  double texture_copy_gain = 0.10;
  int texture_window_px = 15;  // odd side of the box filter that defines the local mean

  // Range warp: output ~ (inverse depth)^gamma, gamma = 1 + gamma_sigma * x_k.
  double gamma_sigma = 0.03;

  double pixel_noise_sigma = 0.008;  // relative, iid per pixel and frame

  // Unknown affine: s_k = exp(log_scale_sigma * x_k), t_k = shift_mean + shift_sigma * y_k, in
  // units of the normalization r_k (the frame's median inverse depth, or its running mean).
  double log_scale_sigma = 0.3;
  double shift_mean = 0.2;
  double shift_sigma = 0.05;

  // Sky / no-hit pixels enter as this fraction of the median inverse depth (as if 1/0.02 = 50x
  // farther than the median), so they come out small but, as in a real network, not special.
  double sky_inverse_fraction = 0.02;

  // Stable model only: AR(1) correlation time of the hidden state, in frames (200 = 10 s at 20 Hz).
  double temporal_correlation_frames = 200.0;
  // Stable model only: correlation time of the unknown affine (s_k, t_k) and time constant of the
  // normalization r_k, in frames (2000 = 100 s at 20 Hz). A video network keeps its output's
  // relation to inverse depth across the video; it drifts only slowly (about 1 % of scale per
  // frame, 3 % over a 10-frame window here), while its errors within the image change with the
  // scene (temporal_correlation_frames).
  double affine_correlation_frames = 2000.0;
};

// VDA-like video model: temporally stable, latency 0.044 s.
DepthNetworkModel StableModel();
// DAAC-like per-frame model: error state redrawn every frame, somewhat worse, latency 0.012 s.
DepthNetworkModel FlickerModel();

// Throws std::invalid_argument naming the model and the field when a parameter is out of range.
void ValidateDepthNetworkModel(const DepthNetworkModel& model);

class SimulatedDepthNetwork {
 public:
  // Throws std::invalid_argument for an invalid model. Same model + seed + inputs = same outputs.
  SimulatedDepthNetwork(const DepthNetworkModel& model, uint64_t seed);

  // depth_m: CV_32F metric z-depth (0 or non-finite = no hit / sky; negative throws);
  // image_gray: CV_8U, same size. Call once per frame, in order. Returns CV_32F relative inverse
  // depth with an unknown scale s > 0 and shift t (larger = closer). Throws std::invalid_argument
  // for empty images, a size mismatch or wrong types.
  cv::Mat Predict(const cv::Mat& depth_m, const cv::Mat& image_gray);

  const DepthNetworkModel& model() const { return model_; }
  // Number of frames predicted so far.
  int64_t frame_count() const { return frame_count_; }

 private:
  void AdvanceState();

  DepthNetworkModel model_;
  cv::RNG state_rng_;  // hidden error state
  cv::RNG noise_rng_;  // per-pixel noise; separate so the state stream does not depend on size
  double rho_ = 0.0;         // AR(1) coefficient per frame
  double rho_affine_ = 0.0;  // the same for (s_k, t_k) and the normalization's memory
  int64_t frame_count_ = 0;
  double log_norm_ = 0.0;  // log r_k (stable model; valid once a frame had a hit)
  bool has_norm_ = false;

  // Hidden state, each component unit-variance Gaussian.
  double x_log_scale_ = 0.0;
  double x_shift_ = 0.0;
  double x_gamma_ = 0.0;
  cv::Mat x_grid_;  // CV_64F, distortion_grid_rows x distortion_grid_cols

  // Work buffers, reused across frames of equal size.
  cv::Mat u_, work_, field_, noise_, local_mean_;
};

}  // namespace mdevio::sim
