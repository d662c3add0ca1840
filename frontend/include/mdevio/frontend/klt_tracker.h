#pragma once
// The KLT feature tracker, doing what VINS-Mono's feature_tracker does, frame by frame:
//   1. tracking image: grey camera image (or the DIFT composition, options.dift.enabled),
//      then CLAHE (options.equalize);
//   2. pyramidal LK from the previous frame's features (optionally from predicted positions, and
//      with a backward check), dropping lost features and features within border_px of the edge;
//   3. fundamental-matrix RANSAC on the undistorted points of the surviving tracks;
//   4. min-distance mask: tracks sorted by length (longest first, ties by id) keep their place,
//      tracks within min_distance_px of a longer one are dropped;
//   5. new Shi-Tomasi corners outside the mask, up to max_features in total (ShiTomasiDetector:
//      cv::goodFeaturesToTrack's algorithm on reused buffers);
//   6. per feature: undistorted normalized point, velocities, and the depth map's value.
// Features whose pixel cannot be lifted by the camera model are dropped.
//
// Cost: the pyramids, masks, detector buffers and feature arrays are members reused frame to
// frame; after the first frame only OpenCV's internals allocate small buffers (LK, CLAHE,
// findFundamentalMat).
// Not thread-safe: one tracker per camera, driven from one thread; it starts no threads.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/dift.h"
#include "mdevio/frontend/feature_frame.h"
#include "mdevio/frontend/klt_tracker_options.h"

namespace mdevio {

// Wall-clock time of each stage of the last TrackFrame, ms (steady_clock; for profiling).
struct KltStageTimes {
  double prepare_ms = 0.0;   // grey conversion / DIFT composition and CLAHE
  double pyramid_ms = 0.0;   // image pyramid with derivatives
  double lk_ms = 0.0;        // forward (and backward) LK, border check, lifting
  double ransac_ms = 0.0;    // fundamental RANSAC
  double detect_ms = 0.0;    // min-distance mask and Shi-Tomasi detection
  double output_ms = 0.0;    // feature frame, depth sampling
  double total_ms = 0.0;
};

class KltTracker {
 public:
  // Validates options (std::invalid_argument naming the field); camera must not be null.
  KltTracker(const KltTrackerOptions& options, std::shared_ptr<const CameraModel> camera);
  ~KltTracker();
  KltTracker(const KltTracker&) = delete;
  KltTracker& operator=(const KltTracker&) = delete;

  // Tracks into a new image and returns its features; the reference stays valid until the next
  // call (copy it to keep it). `image`: CV_8UC1 grey or CV_8UC3 BGR, of the camera's size, t_ns
  // strictly after the previous frame's. `depth`: optional CV_32FC1 map of options.depth_kind for
  // this frame (the latest one delivered for this frame or before; see dift.h); used for DIFT and
  // for TrackedFeature::depth_value, any resolution of the image's aspect ratio.
  // Throws std::invalid_argument for an empty image, a wrong type, a size other than the
  // camera's (including a size change mid-sequence), a non-increasing t_ns, or a bad depth map;
  // the tracker's state is unchanged after a throw. A map with NaN pixels is not an error (see
  // dift.h and depth_sampling.h). With DIFT enabled and no map, the frame is tracked on the
  // plain grey image.
  const FeatureFrame& TrackFrame(std::int64_t t_ns, const cv::Mat& image,
                                 const cv::Mat& depth = cv::Mat());

  // As above, starting LK for every previous feature at the pixel its ray rotates to:
  // R_prev_cur is the rotation of the current camera frame in the previous one (p_prev =
  // R_prev_cur p_cur), e.g. from the gyro and the camera-IMU extrinsic. Ignores translation, which
  // is right for distant points and small steps.
  const FeatureFrame& TrackFrame(std::int64_t t_ns, const cv::Mat& image,
                                 const Eigen::Matrix3d& R_prev_cur, const cv::Mat& depth = cv::Mat());

  // As above with explicit predictions: predicted_px[i] is where the i-th feature of the previous
  // FeatureFrame is expected; the size must match that frame's feature count.
  const FeatureFrame& TrackFrame(std::int64_t t_ns, const cv::Mat& image,
                                 const std::vector<cv::Point2f>& predicted_px,
                                 const cv::Mat& depth = cv::Mat());

  // Forgets all tracks and the previous frame (e.g. after a gap); ids keep increasing.
  void Reset();

  const KltTrackerOptions& options() const { return options_; }
  const CameraModel& camera() const { return *camera_; }
  // The image the last frame was tracked on (after DIFT and CLAHE), for display and tests.
  const cv::Mat& tracking_image() const;
  const KltStageTimes& last_stage_times() const;

 private:
  struct State;
  enum class PredictionKind { kNone, kRotation, kPixels };
  const FeatureFrame& Track(std::int64_t t_ns, const cv::Mat& image, const cv::Mat& depth,
                            PredictionKind kind, const Eigen::Matrix3d* R_prev_cur,
                            const std::vector<cv::Point2f>* predicted_px);

  KltTrackerOptions options_;
  std::shared_ptr<const CameraModel> camera_;
  std::unique_ptr<State> state_;
};

}  // namespace mdevio
