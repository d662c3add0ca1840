#include "vio_stream.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/factors/so3.h"
#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/klt_tracker.h"
#include "vio_input.h"

namespace mdevio::vio {

VioStream::VioStream(const VioConfig& config, const std::string& config_path)
    : config_(config), config_path_(config_path) {
  if (!config_.camera)
    throw std::runtime_error(config_path + ": a live stream has no calibration; give "
                             "image_width, image_height and projection_parameters");
  if (!config_.R_i_c)
    throw std::runtime_error(config_path + ": a live stream has no calibration; give "
                             "extrinsicRotation and extrinsicTranslation (or body_T_cam0)");
  if (config_.estimator.depth.any() || config_.tracker.dift.enabled)
    throw std::runtime_error(config_path + ": variant " + VariantName(config_.variant) +
                             " needs depth maps, which this program does not compute; use the "
                             "baseline (no depth keys)");
  eo_ = config_.estimator;
  eo_.T_b_c.linear() = *config_.R_i_c;
  eo_.T_b_c.translation() = *config_.p_i_c;
  camera_ = CreateCameraModel(*config_.camera);
  tracker_ = std::make_unique<KltTracker>(config_.tracker, camera_);
  gate_ = std::make_unique<PublishRateGate>(config_.freq_hz.value_or(0.0));
}

VioStream::~VioStream() = default;

bool VioStream::AddImu(const ImuSample& s) {
  if (!imu_.empty() && s.t_ns <= imu_.back().t_ns) return false;
  if (!s.acc.allFinite() || !s.gyr.allFinite()) return false;
  imu_.push_back(s);
  return true;
}

bool VioStream::AddImage(int64_t t_ns, const cv::Mat& image) {
  if (t_ns <= last_frame_t_ || image.empty()) return false;
  // A frame of another size cannot be tracked against the calibration: dropped and counted,
  // as mdevio_vio skips such a frame in a dataset folder, instead of stopping the stream.
  if (image.cols != config_.camera->width || image.rows != config_.camera->height) {
    ++wrong_size_;
    return false;
  }
  last_frame_t_ = t_ns;
  frames_.emplace_back(t_ns, image);
  return true;
}

void VioStream::Start() {
  // As mdevio_vio: the file's noise keys, VINS-Mono's converted at the samples' period; there
  // is no sequence calibration to fall back on.
  datasets::ImuCalibration none;
  noise_line_ = ResolveImuNoise(config_.noise, none, MedianImuPeriod(imu_), config_path_,
                                "the IMU topic", &eo_.imu);
  eo_.Validate();
  cv::setNumThreads(eo_.num_threads);
  estimator_ = std::make_unique<backend::SlidingWindowEstimator>(eo_, config_.init);
}

// Samples before the one the next gyro integration starts from are no longer needed; they are
// erased in chunks, so a stream of any length holds about a chunk plus the unprocessed samples.
void VioStream::TrimImu() {
  constexpr size_t kChunk = 256;  // 1.3 s at 200 Hz
  if (imu_next_ == 0 || gyro_from_ < 1) return;
  const size_t used = std::min(gyro_from_ - 1, imu_next_ - 1);
  if (used < kChunk) return;
  imu_.erase(imu_.begin(), imu_.begin() + static_cast<std::ptrdiff_t>(used));
  imu_next_ -= used;
  gyro_from_ -= used;
}

std::vector<VioStreamOutput> VioStream::Process(bool end_of_stream) {
  std::vector<VioStreamOutput> outputs;
  while (!frames_.empty() && !imu_.empty()) {
    const int64_t t_img = frames_.front().first;
    const double td = estimator_ ? estimator_->td_s() : eo_.td_s;
    const int64_t t_imu = t_img + static_cast<int64_t>(std::llround(td * 1e9));
    if (t_imu < imu_.front().t_ns) {  // before the first IMU sample: cannot be placed
      ++skipped_before_imu_;
      frames_.pop_front();
      continue;
    }
    const int64_t t_need = t_imu + static_cast<int64_t>(std::llround(eo_.max_abs_td_s * 2e9));
    // Wait for the first sample at or after t_need (what the offline loop feeds).
    if (imu_.back().t_ns < t_need && !end_of_stream) break;
    if (!estimator_) Start();
    while (imu_next_ < imu_.size() && (imu_next_ == 0 || imu_[imu_next_ - 1].t_ns < t_need))
      estimator_->ProcessImu(imu_[imu_next_++]);
    if (imu_[imu_next_ - 1].t_ns < t_imu) break;  // end of stream: the IMU ends before it
    const cv::Mat image = frames_.front().second;
    frames_.pop_front();
    Eigen::Matrix3d R_prev_cur_i = Eigen::Matrix3d::Identity();
    if (t_prev_imu_ >= 0) {
      while (gyro_from_ < imu_next_ && imu_[gyro_from_].t_ns <= t_prev_imu_) ++gyro_from_;
      for (size_t j = gyro_from_; j < imu_next_; ++j) {
        const ImuSample& p = imu_[j - 1];
        const ImuSample& s = imu_[j];
        const int64_t a = std::max(p.t_ns, t_prev_imu_), b = std::min(s.t_ns, t_imu);
        if (p.t_ns >= t_imu) break;
        if (b <= a) continue;
        R_prev_cur_i =
            R_prev_cur_i *
            ExpQ(Eigen::Vector3d(0.5 * (s.gyr + p.gyr) * ((b - a) * 1e-9))).toRotationMatrix();
      }
    }
    const bool to_estimator = gate_->Accept(t_img);
    const Eigen::Matrix3d R_i_c = eo_.T_b_c.rotation();
    const Eigen::Matrix3d R_c = R_i_c.transpose() * R_prev_cur_i * R_i_c;
    const FeatureFrame& ff = t_prev_imu_ < 0 ? tracker_->TrackFrame(t_img, image)
                                             : tracker_->TrackFrame(t_img, image, R_c);
    t_prev_imu_ = t_imu;
    if (!to_estimator) continue;
    const backend::EstimatorFrameOutput out = estimator_->ProcessFrame(ff);
    ++frames_done_;
    VioStreamOutput o;
    o.t_ns = t_img;
    o.initialized = out.initialized;
    o.state = out.state;
    o.T_i_c = estimator_->T_b_c();
    o.failure = out.failure;
    o.failure_reason = out.failure_reason;
    o.imu_inconsistent = out.imu_inconsistent;
    o.imu_chi2_ratio =
        out.imu_chi2_reference > 0.0 ? out.imu_chi2_mean / out.imu_chi2_reference : 0.0;
    o.features = static_cast<int>(ff.features.size());
    outputs.push_back(o);
    TrimImu();
  }
  return outputs;
}

}  // namespace mdevio::vio
