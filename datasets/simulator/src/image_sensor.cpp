#include "mdevio/simulator/image_sensor.h"

#include <cmath>

namespace mdevio::sim {

cv::Mat ExposeImage(const cv::Mat& radiance, const SensorOptions& o, uint64_t noise_seed) {
  cv::Mat dn = radiance * (255.0 * o.gain);
  if (o.vignetting > 0) {
    // Smooth quadratic fall-off in the normalized radius, 1 at the centre.
    const double cx = 0.5 * (dn.cols - 1), cy = 0.5 * (dn.rows - 1);
    const double r2max = cx * cx + cy * cy;
    for (int y = 0; y < dn.rows; ++y) {
      float* row = dn.ptr<float>(y);
      const double dy2 = (y - cy) * (y - cy);
      for (int x = 0; x < dn.cols; ++x) {
        const double r2 = ((x - cx) * (x - cx) + dy2) / r2max;
        row[x] *= static_cast<float>(1.0 - o.vignetting * r2);
      }
    }
  }
  if (o.noise_sigma_dn > 0) {
    cv::Mat noise(dn.size(), CV_32F);
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma_dn);
    dn += noise;
  }
  cv::Mat out;
  dn.convertTo(out, CV_8U);  // rounds and saturates to [0, 255]
  return out;
}

}  // namespace mdevio::sim
