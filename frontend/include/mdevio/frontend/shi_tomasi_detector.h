#pragma once
// Shi-Tomasi corner detection, the algorithm of cv::goodFeaturesToTrack (min eigenvalue of the
// block-summed structure tensor over 3x3 Sobel gradients, relative quality threshold, 3x3
// non-maximum suppression, strongest first, min distance between corners), plus an optional
// absolute floor on the response, with every image-sized buffer kept between calls.
// Why not cv::goodFeaturesToTrack itself: it allocates ~10 MB of temporaries per call, and
// first-touch page faults on them cost more than the detection itself (on this machine detection
// was ~85% of a 20 ms frame, mostly page faults, under perf). Why the structure tensor is summed
// in one fused pass instead of cv::boxFilter on three float images: the three box filters were
// half of the detector's instructions (callgrind), the fused pass a fifth of that.

#include <vector>

#include <opencv2/core.hpp>

namespace mdevio {

struct ShiTomasiOptions {
  double quality = 0.01;        // keep corners with eigenvalue >= quality * strongest (in mask)
  double min_distance_px = 30;  // between returned corners
  int block_size = 3;           // structure-tensor window, px (odd, >= 3)
  // Absolute floor: keep corners whose structure tensor, averaged over the block, has a smaller
  // eigenvalue >= min_eigenvalue, in (grey levels / px)^2 of the floor image (gradients as
  // Sobel / 8, i.e. a ramp of g grey levels per px has gradient g). The relative `quality`
  // alone lets sensor noise through on an image without texture: the strongest "corner" is
  // then noise itself. 0 disables the floor.
  double min_eigenvalue = 0.0;
};

class ShiTomasiDetector {
 public:
  // Throws std::invalid_argument naming the field for bad options.
  explicit ShiTomasiDetector(const ShiTomasiOptions& options);

  // Up to max_corners corners of `image` (CV_8UC1) where mask (CV_8UC1, same size, or empty) is
  // non-zero, strongest first, appended to *corners after clearing it. As cv::goodFeaturesToTrack,
  // the one-pixel image border never holds a corner. The absolute floor applies to `image`.
  void Detect(const cv::Mat& image, const cv::Mat& mask, int max_corners,
              std::vector<cv::Point2f>* corners);

  // As above, ranking corners on `image` but applying the absolute floor to the response of
  // `floor_image` (CV_8UC1, same size), e.g. the unequalized camera image when detecting on its
  // CLAHE version, whose grey levels mean nothing absolute. The floor image's response is only
  // evaluated at the candidates (local maxima above the relative threshold).
  void Detect(const cv::Mat& image, const cv::Mat& floor_image, const cv::Mat& mask,
              int max_corners, std::vector<cv::Point2f>* corners);

  const ShiTomasiOptions& options() const { return options_; }

 private:
  struct Candidate {
    float value;
    int index;  // y * cols + x
  };
  // Min eigenvalue of the block-summed Sobel structure tensor at every pixel (raw units:
  // 64 * block_size^2 times the (grey level / px)^2 of min_eigenvalue), into *eig.
  void Response(const cv::Mat& image, cv::Mat* eig);
  // floor_image: where the absolute floor is measured; nullptr: on eig itself.
  void Select(const cv::Mat& eig, const cv::Mat* floor_image, const cv::Mat& mask, int max_corners,
              std::vector<cv::Point2f>* corners);

  ShiTomasiOptions options_;
  cv::Mat dx_, dy_, eig_;
  std::vector<float> va_, vb_, vc_;  // block column sums of one row, padded by block_size / 2
  std::vector<Candidate> candidates_;
  std::vector<int> cell_head_, next_in_cell_;
};

}  // namespace mdevio
