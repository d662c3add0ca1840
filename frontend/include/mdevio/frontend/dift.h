#pragma once
// Depth-Injected Feature Tracking (paper section 3.2): the tracking image is the camera image
// with a normalized depth map mixed in at the weight grey conversion gives the blue channel,
//   RGB camera:  I_track = 0.299 R + 0.587 G + 0.114 D
//   grey camera: I_track = 0.886 I + 0.114 D          (0.886 = 0.299 + 0.587)
// so depth edges add gradient where the texture is flat, and the tracker runs unchanged on it.
//
// D, the 8-bit depth: take the quantity q of the chosen variant per pixel (inverse depth for
// "Inverse DIFT", metric depth for "Metric DIFT"; q = 1/v when the map holds the other kind),
// clamp it to [lo, hi] = its low..high percentiles (default 2%..98%) over the valid pixels, and
// map linearly:  D = floor((clamp(q, lo, hi) - lo) * (255 / (hi - lo)) + 0.5), in double.
//   - Percentiles interpolate linearly between order statistics at p (n - 1) (numpy's default).
//   - Invalid pixels (NaN, Inf, <= 0) take no part in the percentiles and are given the "far"
//     end: D = 0 for inverse depth, 255 for metric depth. A map without valid pixels, or with
//     hi == lo, gives that constant D everywhere (no structure to inject).
//   - Mixing is exact integer arithmetic: (886 I + 114 D + 500) / 1000, and likewise for RGB.
//   - A map of another resolution than the image: D is computed at the map's resolution, then
//     resized to the image with bilinear interpolation (so invalid pixels never bleed as NaN).
//     Aspect ratios must agree within 5% (else std::invalid_argument).
//
// Which map: the caller hands the map to use for the frame, and must guarantee it is the latest
// one the depth worker delivered for that frame or before, never one of a later frame.
//
// Not thread-safe (holds scratch buffers); one composer per tracker.

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "mdevio/frontend/depth_map.h"

namespace mdevio {

enum class DiftVariant {
  kInverse,  // inject inverse depth: near is bright
  kMetric,   // inject metric depth: near is dark
};

struct DiftOptions {
  bool enabled = false;  // the one switch: compose the tracking image or track the camera image
  DiftVariant variant = DiftVariant::kInverse;
  double low_percentile = 0.02;   // fraction in [0, 1)
  double high_percentile = 0.98;  // fraction in (low_percentile, 1]

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

// Linear-interpolated percentile p in [0, 1] of [begin, end) (non-empty); reorders the range.
double Percentile(float* begin, float* end, double p);

class DiftComposer {
 public:
  explicit DiftComposer(const DiftOptions& options);  // validates
  ~DiftComposer();
  DiftComposer(DiftComposer&&) noexcept;
  DiftComposer& operator=(DiftComposer&&) noexcept;

  // depth (CV_32FC1 holding `kind`) -> d_u8 (CV_8UC1, the map's size). Throws on a bad map.
  void NormalizeDepth(const cv::Mat& depth, DepthKind kind, cv::Mat* d_u8);

  // image (CV_8UC1 grey, or CV_8UC3 in OpenCV's BGR order) + depth -> tracking image (CV_8UC1,
  // the image's size). Throws std::invalid_argument for an empty image, another image type, or a
  // bad depth map. tracking_image may not alias image.
  void Compose(const cv::Mat& image, const cv::Mat& depth, DepthKind kind,
               cv::Mat* tracking_image);

  // The clamp range [lo, hi] of the last NormalizeDepth, in the variant's quantity (NaN if the
  // map had no valid pixel).
  double clamp_low() const { return low_; }
  double clamp_high() const { return high_; }
  const DiftOptions& options() const { return options_; }

 private:
  struct Scratch;  // order-statistics helper (dift.cpp)
  DiftOptions options_;
  std::unique_ptr<Scratch> scratch_;
  std::vector<float> values_;  // valid q values, reused frame to frame
  cv::Mat d_u8_;               // D at the map's resolution
  cv::Mat d_resized_;          // D at the image's resolution
  double low_ = 0.0, high_ = 0.0;
};

}  // namespace mdevio
