#include "mdevio/simulator/simulated_depth_network.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace mdevio::sim {
namespace {

// Below this a "hit" is not a plausible metric depth (1/z would overflow float).
constexpr float kMinDepthM = 1e-6f;
// Stride of the pixel subsample used for the per-frame median (keeps it well under a millisecond).
constexpr int kMedianStride = 4;

// Bijective 64-bit mixer, so that nearby seeds give unrelated RNG streams.
uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

[[noreturn]] void Fail(const DepthNetworkModel& m, const char* field, double value,
                       const char* requirement) {
  std::ostringstream os;
  os << "DepthNetworkModel '" << m.name << "': " << field << " = " << value << " " << requirement;
  throw std::invalid_argument(os.str());
}

void CheckRange(const DepthNetworkModel& m, const char* field, double value, double lo, double hi,
                const char* requirement) {
  if (!std::isfinite(value) || value < lo || value > hi) Fail(m, field, value, requirement);
}

std::string TypeName(int type) { return cv::typeToString(type); }

// Median of the inverse depth over hit pixels; 0 when the frame has no hit at all.
float MedianInverseDepth(const cv::Mat& depth_m, std::vector<float>* scratch) {
  for (int stride : {kMedianStride, 1}) {
    scratch->clear();
    for (int r = 0; r < depth_m.rows; r += stride) {
      const float* z = depth_m.ptr<float>(r);
      for (int c = 0; c < depth_m.cols; c += stride) {
        if (std::isfinite(z[c]) && z[c] > 0.f) scratch->push_back(1.f / z[c]);
      }
    }
    if (!scratch->empty()) break;  // fall back to every pixel only for tiny hit regions
  }
  if (scratch->empty()) return 0.f;
  auto mid = scratch->begin() + static_cast<std::ptrdiff_t>(scratch->size() / 2);
  std::nth_element(scratch->begin(), mid, scratch->end());
  return *mid;
}

}  // namespace

DepthNetworkModel StableModel() {
  DepthNetworkModel m;  // the struct defaults are the stable model
  m.name = "stable_vda_like";
  m.temporal = DepthNetworkModel::Temporal::kStable;
  m.latency_s = 0.044;
  return m;
}

DepthNetworkModel FlickerModel() {
  DepthNetworkModel m;
  m.name = "flicker_daac_like";
  m.temporal = DepthNetworkModel::Temporal::kFlicker;
  m.latency_s = 0.012;
  // A lighter per-frame model: coarser edges, more texture leakage, more noise.
  m.distortion_sigma = 0.12;
  m.edge_dilation_px = 2;
  m.edge_blur_sigma_px = 2.0;
  m.texture_copy_gain = 0.15;
  m.gamma_sigma = 0.05;
  m.pixel_noise_sigma = 0.012;
  return m;
}

void ValidateDepthNetworkModel(const DepthNetworkModel& m) {
  if (m.name.empty()) throw std::invalid_argument("DepthNetworkModel: name must not be empty");
  if (m.temporal != DepthNetworkModel::Temporal::kStable &&
      m.temporal != DepthNetworkModel::Temporal::kFlicker) {
    Fail(m, "temporal", static_cast<int>(m.temporal), "is not kStable or kFlicker");
  }
  CheckRange(m, "latency_s", m.latency_s, 0.0, 10.0, "must be in [0, 10] s");
  CheckRange(m, "distortion_sigma", m.distortion_sigma, 0.0, 1.0, "must be in [0, 1]");
  CheckRange(m, "distortion_grid_cols", m.distortion_grid_cols, 2, 256, "must be in [2, 256]");
  CheckRange(m, "distortion_grid_rows", m.distortion_grid_rows, 2, 256, "must be in [2, 256]");
  CheckRange(m, "edge_dilation_px", m.edge_dilation_px, 0, 50, "must be in [0, 50] px");
  CheckRange(m, "edge_blur_sigma_px", m.edge_blur_sigma_px, 0.0, 50.0, "must be in [0, 50] px");
  CheckRange(m, "texture_copy_gain", m.texture_copy_gain, 0.0, 0.5, "must be in [0, 0.5]");
  CheckRange(m, "texture_window_px", m.texture_window_px, 3, 255, "must be in [3, 255] px");
  if (m.texture_window_px % 2 == 0) Fail(m, "texture_window_px", m.texture_window_px, "must be odd");
  CheckRange(m, "gamma_sigma", m.gamma_sigma, 0.0, 0.3, "must be in [0, 0.3]");
  CheckRange(m, "pixel_noise_sigma", m.pixel_noise_sigma, 0.0, 0.1, "must be in [0, 0.1]");
  CheckRange(m, "log_scale_sigma", m.log_scale_sigma, 0.0, 3.0, "must be in [0, 3]");
  CheckRange(m, "shift_mean", m.shift_mean, -1e3, 1e3, "must be finite, |.| <= 1e3");
  CheckRange(m, "shift_sigma", m.shift_sigma, 0.0, 1e3, "must be in [0, 1e3]");
  CheckRange(m, "sky_inverse_fraction", m.sky_inverse_fraction, 1e-6, 1.0,
             "must be in [1e-6, 1] (sky must stay positive and farther than the median)");
  if (m.temporal == DepthNetworkModel::Temporal::kStable) {
    CheckRange(m, "temporal_correlation_frames", m.temporal_correlation_frames, 1e-3, 1e9,
               "must be in [1e-3, 1e9] frames for a stable model");
    CheckRange(m, "affine_correlation_frames", m.affine_correlation_frames, 1e-3, 1e9,
               "must be in [1e-3, 1e9] frames for a stable model");
  }
}

SimulatedDepthNetwork::SimulatedDepthNetwork(const DepthNetworkModel& model, uint64_t seed)
    : model_(model),
      state_rng_(SplitMix64(seed)),
      noise_rng_(SplitMix64(seed ^ 0xD1B54A32D192ED03ull)) {
  ValidateDepthNetworkModel(model_);
  const bool stable = model_.temporal == DepthNetworkModel::Temporal::kStable;
  rho_ = stable ? std::exp(-1.0 / model_.temporal_correlation_frames) : 0.0;
  rho_affine_ = stable ? std::exp(-1.0 / model_.affine_correlation_frames) : 0.0;
  x_grid_ = cv::Mat::zeros(model_.distortion_grid_rows, model_.distortion_grid_cols, CV_64F);
}

void SimulatedDepthNetwork::AdvanceState() {
  // First frame: draw from the stationary law. Later: AR(1) with unit stationary variance, so
  // the marginal error of every frame is the same for both temporal models; only the
  // frame-to-frame correlation differs.
  const bool first = frame_count_ == 0;
  auto step = [&](double x, double rho) {
    if (first) rho = 0.0;
    return rho * x + std::sqrt(1.0 - rho * rho) * state_rng_.gaussian(1.0);
  };
  x_log_scale_ = step(x_log_scale_, rho_affine_);
  x_shift_ = step(x_shift_, rho_affine_);
  x_gamma_ = step(x_gamma_, rho_);
  for (int r = 0; r < x_grid_.rows; ++r) {
    double* g = x_grid_.ptr<double>(r);
    for (int c = 0; c < x_grid_.cols; ++c) g[c] = step(g[c], rho_);
  }
}

cv::Mat SimulatedDepthNetwork::Predict(const cv::Mat& depth_m, const cv::Mat& image_gray) {
  if (depth_m.empty()) throw std::invalid_argument("SimulatedDepthNetwork::Predict: depth_m is empty");
  if (image_gray.empty()) {
    throw std::invalid_argument("SimulatedDepthNetwork::Predict: image_gray is empty");
  }
  if (depth_m.type() != CV_32FC1) {
    throw std::invalid_argument("SimulatedDepthNetwork::Predict: depth_m must be CV_32FC1, got " +
                                TypeName(depth_m.type()));
  }
  if (image_gray.type() != CV_8UC1) {
    throw std::invalid_argument(
        "SimulatedDepthNetwork::Predict: image_gray must be CV_8UC1, got " +
        TypeName(image_gray.type()));
  }
  if (depth_m.size() != image_gray.size()) {
    std::ostringstream os;
    os << "SimulatedDepthNetwork::Predict: size mismatch, depth_m is " << depth_m.cols << "x"
       << depth_m.rows << ", image_gray is " << image_gray.cols << "x" << image_gray.rows;
    throw std::invalid_argument(os.str());
  }
  const int rows = depth_m.rows;
  const int cols = depth_m.cols;

  // Scale-free inverse depth: dividing by the frame median (per-frame model) or by a slow running
  // geometric mean of it (video model) removes the metric scale exactly, as an affine-invariant
  // network never sees it; the video model's output keeps following inverse depth across frames.
  std::vector<float> scratch;
  scratch.reserve(static_cast<size_t>(rows / kMedianStride + 1) * (cols / kMedianStride + 1));
  const float median_inv = MedianInverseDepth(depth_m, &scratch);
  if (median_inv > 0.f) {
    const double log_median = std::log(static_cast<double>(median_inv));
    log_norm_ = has_norm_ ? rho_affine_ * log_norm_ + (1.0 - rho_affine_) * log_median : log_median;
    has_norm_ = true;
  }
  const float inv_norm = has_norm_ ? static_cast<float>(std::exp(-log_norm_)) : 1.f;
  // Sky sits at a fixed fraction of this frame's median inverse depth.
  const float sky = static_cast<float>(model_.sky_inverse_fraction) *
                    (median_inv > 0.f ? median_inv * inv_norm : 1.f);
  u_.create(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    const float* z = depth_m.ptr<float>(r);
    float* u = u_.ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      const float zc = z[c];
      if (!std::isfinite(zc) || zc == 0.f) {
        u[c] = sky;
      } else if (zc < kMinDepthM) {  // negative, or too small to be a metric depth
        std::ostringstream os;
        os << "SimulatedDepthNetwork::Predict: depth_m(" << r << ", " << c << ") = " << zc
           << " m; a hit must be > " << kMinDepthM << " m (0 or non-finite = no hit)";
        throw std::invalid_argument(os.str());
      } else {
        u[c] = (1.f / zc) * inv_norm;
      }
    }
  }

  AdvanceState();
  ++frame_count_;

  // Edge bleeding: near (large inverse depth) surfaces grow, then edges smear into ramps.
  if (model_.edge_dilation_px > 0) {
    const int k = 2 * model_.edge_dilation_px + 1;
    cv::dilate(u_, work_, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    std::swap(u_, work_);
  }
  if (model_.edge_blur_sigma_px > 0.0) {
    const int k = 2 * static_cast<int>(std::ceil(3.0 * model_.edge_blur_sigma_px)) + 1;
    cv::GaussianBlur(u_, work_, cv::Size(k, k), model_.edge_blur_sigma_px, 0.0,
                     cv::BORDER_REPLICATE);
    std::swap(u_, work_);
  }

  // Range warp; u_ > 0 everywhere because sky enters as a positive value.
  const double gamma = 1.0 + model_.gamma_sigma * x_gamma_;
  if (gamma != 1.0) cv::pow(u_, gamma, u_);

  // Low-frequency multiplicative field: exp at the nodes, bicubic to full resolution.
  cv::Mat nodes;
  cv::exp(x_grid_ * model_.distortion_sigma, nodes);
  nodes.convertTo(nodes, CV_32F);
  cv::resize(nodes, field_, cv::Size(cols, rows), 0.0, 0.0, cv::INTER_CUBIC);

  const bool texture = model_.texture_copy_gain > 0.0;
  if (texture) {
    cv::boxFilter(image_gray, local_mean_, CV_32F,
                  cv::Size(model_.texture_window_px, model_.texture_window_px), cv::Point(-1, -1),
                  true, cv::BORDER_REPLICATE);
  }
  const bool noisy = model_.pixel_noise_sigma > 0.0;
  if (noisy) {
    noise_.create(rows, cols, CV_32F);
    noise_rng_.fill(noise_, cv::RNG::NORMAL, 0.0, 1.0);
  }

  const float s = static_cast<float>(std::exp(model_.log_scale_sigma * x_log_scale_));
  const float t = static_cast<float>(model_.shift_mean + model_.shift_sigma * x_shift_);
  const float tex_gain = static_cast<float>(model_.texture_copy_gain / 255.0);
  const float noise_sigma = static_cast<float>(model_.pixel_noise_sigma);

  cv::Mat out(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    const float* u = u_.ptr<float>(r);
    const float* f = field_.ptr<float>(r);
    const uint8_t* img = image_gray.ptr<uint8_t>(r);
    const float* mean = texture ? local_mean_.ptr<float>(r) : nullptr;
    const float* n = noisy ? noise_.ptr<float>(r) : nullptr;
    float* o = out.ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      float v = u[c] * f[c];
      if (texture) v *= 1.f + tex_gain * (static_cast<float>(img[c]) - mean[c]);
      if (noisy) v *= 1.f + noise_sigma * n[c];
      o[c] = s * v + t;
    }
  }
  return out;
}

}  // namespace mdevio::sim
