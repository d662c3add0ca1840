// Image formation after the optics: exposure gain, vignetting, Gaussian read noise and
// 8-bit quantization. Motion blur is produced upstream by averaging sub-frame radiance.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace mdevio::sim {

struct SensorOptions {
  double gain = 1.0;            // digital number per unit radiance / 255; < 1 is dim light
  double noise_sigma_dn = 2.0;  // Gaussian read noise [DN]
  double vignetting = 0.25;     // relative fall-off at the image corner (0: none)
  double exposure_s = 0.0;      // exposure time; > 0 with blur_subframes > 1 gives motion blur
  int blur_subframes = 1;       // radiance renders averaged over the exposure
};

// radiance: CV_32F, linear, ~[0, 1]. noise_seed makes the noise of each frame reproducible.
cv::Mat ExposeImage(const cv::Mat& radiance, const SensorOptions& options, uint64_t noise_seed);

}  // namespace mdevio::sim
