// The VIO fed message by message (IMU samples and images as they arrive, e.g. from ROS
// topics), with the per-frame steps of vio_runner.cpp's offline loop in the same order: frames
// before the first IMU sample skipped, IMU fed through the first sample at or after
// frame time + td + 2 max_abs_td, the gyro rotation since the previous frame as the tracker's
// prediction, VINS-Mono's freq gate, then the estimator. A frame waits until that IMU has
// arrived, so the same streams give the same results as mdevio_vio on the same data, however
// the two streams interleave. Baseline only: variants that need depth maps are refused.
//
// Thread safety: none; one thread calls everything.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "mdevio/factors/imu_preintegration.h"
#include "vio_config.h"

namespace mdevio {
class CameraModel;
class KltTracker;
namespace backend {
class SlidingWindowEstimator;
}
}  // namespace mdevio

namespace mdevio::vio {

struct VioStreamOutput {
  int64_t t_ns = 0;        // the image's stamp
  bool initialized = false;
  ImuState state;          // the IMU (body) frame in the world, when initialized
  Eigen::Isometry3d T_i_c = Eigen::Isometry3d::Identity();  // the extrinsic in use
  bool failure = false;    // the estimator was reset on this frame
  std::string failure_reason;
  // The IMU consistency monitor's episode starts on this frame (EstimatorOptions::
  // imu_inconsistency_ratio), with the IMU residual's ratio to the run's level.
  bool imu_inconsistent = false;
  double imu_chi2_ratio = 0.0;
  int features = 0;
};

class VioStream {
 public:
  // config: LoadVioConfig's result; it must give the camera and the extrinsic (a live stream
  // has no sequence calibration) and no depth variant. Throws std::runtime_error naming
  // config_path. The IMU noise is resolved when the first frame is processed (VINS-Mono's
  // per-sample keys are converted at the median period of the samples received by then).
  VioStream(const VioConfig& config, const std::string& config_path);
  ~VioStream();
  VioStream(const VioStream&) = delete;
  VioStream& operator=(const VioStream&) = delete;

  // Returns false (and drops the sample or image) when it is not after the previous one, is
  // not finite (IMU), or is empty or of another size than the calibration's (image; counted in
  // frames_of_wrong_size()).
  bool AddImu(const ImuSample& sample);
  bool AddImage(int64_t t_ns, const cv::Mat& image);

  // Processes the waiting frames whose IMU has arrived, in order; one output per frame that
  // went to the estimator. end_of_stream: no more IMU will come (process what is covered).
  std::vector<VioStreamOutput> Process(bool end_of_stream = false);

  size_t waiting_frames() const { return frames_.size(); }
  int frames_skipped_before_imu() const { return skipped_before_imu_; }
  int frames_to_estimator() const { return frames_done_; }
  int frames_of_wrong_size() const { return wrong_size_; }
  // IMU samples held (the processed ones are erased as the stream goes on).
  size_t buffered_imu() const { return imu_.size(); }
  const std::string& noise_line() const { return noise_line_; }

 private:
  void Start();
  void TrimImu();

  VioConfig config_;
  std::string config_path_;
  std::shared_ptr<const CameraModel> camera_;
  std::unique_ptr<KltTracker> tracker_;
  std::unique_ptr<backend::SlidingWindowEstimator> estimator_;
  backend::EstimatorOptions eo_;
  std::unique_ptr<PublishRateGate> gate_;
  std::string noise_line_;
  std::vector<ImuSample> imu_;  // from the last one still needed (the gyro integration indexes it)
  size_t imu_next_ = 0, gyro_from_ = 1;
  std::deque<std::pair<int64_t, cv::Mat>> frames_;
  int64_t last_frame_t_ = -1, t_prev_imu_ = -1;
  int skipped_before_imu_ = 0, frames_done_ = 0, wrong_size_ = 0;
};

}  // namespace mdevio::vio
