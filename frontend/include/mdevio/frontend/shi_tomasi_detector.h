#pragma once
// Shi-Tomasi corner detection, the algorithm of cv::goodFeaturesToTrack (min eigenvalue of the
// 3x3-summed structure tensor over Sobel gradients, relative quality threshold, 3x3 non-maximum
// suppression, strongest first, min distance between corners), with every image-sized buffer
// kept between calls. Why not cv::goodFeaturesToTrack itself: it allocates ~10 MB of temporaries
// per call, and first-touch page faults on them cost more than the detection itself (on this
// machine detection was ~85% of a 20 ms frame, mostly page faults, under perf).

#include <vector>

#include <opencv2/core.hpp>

namespace mdevio {

struct ShiTomasiOptions {
  double quality = 0.01;        // keep corners with eigenvalue >= quality * strongest (in mask)
  double min_distance_px = 30;  // between returned corners
  int block_size = 3;           // structure-tensor window, px (odd, >= 3)
};

class ShiTomasiDetector {
 public:
  explicit ShiTomasiDetector(const ShiTomasiOptions& options);

  // Up to max_corners corners of `image` (CV_8UC1) where mask (CV_8UC1, same size, or empty) is
  // non-zero, strongest first, appended to *corners after clearing it. As cv::goodFeaturesToTrack,
  // the one-pixel image border never holds a corner.
  void Detect(const cv::Mat& image, const cv::Mat& mask, int max_corners,
              std::vector<cv::Point2f>* corners);

 private:
  struct Candidate {
    float value;
    int index;  // y * cols + x
  };
  ShiTomasiOptions options_;
  cv::Mat dx_, dy_, dxx_, dxy_, dyy_, sxx_, sxy_, syy_, eig_, dilated_;
  std::vector<Candidate> candidates_;
  std::vector<int> cell_head_, next_in_cell_;
};

}  // namespace mdevio
