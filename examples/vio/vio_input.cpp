#include "vio_input.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "mdevio/datasets/image_io.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::vio {
namespace {

[[noreturn]] void Fail(const std::string& name, const std::string& what) {
  throw std::runtime_error("sequence '" + name + "': " + what);
}

// Shared by both sources: frames, calibration and IMU samples into the IMU frame.
void FillCommon(const std::string& name, const datasets::CameraCalibration& camera,
                const datasets::ImuCalibration& imu,
                const std::vector<datasets::ImuRecord>& records, VioInput* in) {
  in->name = name;
  const Eigen::Isometry3d& T_b_i = imu.T_b_i;
  const Eigen::Matrix3d R = T_b_i.rotation();
  if (!T_b_i.matrix().allFinite() ||
      (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    Fail(name, "imu.T_b_i is not a rigid transform");
  if (!camera.T_b_c.matrix().allFinite()) Fail(name, "camera.T_b_c is not finite");
  in->T_i_b = T_b_i.inverse();
  in->camera = camera;
  in->camera.T_b_c = in->T_i_b * camera.T_b_c;
  in->imu = imu;
  if (records.empty()) Fail(name, "has no IMU samples (the VIO needs an IMU)");
  in->imu_samples.reserve(records.size());
  for (size_t k = 0; k < records.size(); ++k) {
    const datasets::ImuRecord& r = records[k];
    if (!r.acc.allFinite() || !r.gyr.allFinite())
      Fail(name, "IMU sample " + std::to_string(k) + " (t_ns " + std::to_string(r.t_ns) +
                     ") is not finite");
    if (k > 0 && r.t_ns <= records[k - 1].t_ns)
      Fail(name, "IMU sample " + std::to_string(k) + " (t_ns " + std::to_string(r.t_ns) +
                     ") is not after the previous one");
    in->imu_samples.push_back(ImuSample{r.t_ns, r.acc, r.gyr});
  }
  if (in->frame_t_ns.empty()) Fail(name, "has no image frames");
  for (size_t k = 1; k < in->frame_t_ns.size(); ++k)
    if (in->frame_t_ns[k] <= in->frame_t_ns[k - 1])
      Fail(name, "frame " + std::to_string(k) + " (t_ns " + std::to_string(in->frame_t_ns[k]) +
                     ") is not after the previous frame");
}

// The last few rendered frames, so that the image (main thread) and the ground-truth depth (the
// depth worker's thread, a little later) of a frame cost one render.
class RenderCache {
 public:
  explicit RenderCache(std::shared_ptr<const sim::SimulatedSequence> seq) : seq_(std::move(seq)) {}
  sim::SimFrame Get(size_t k) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& f : frames_)
        if (f.index == k) return f;
    }
    sim::SimFrame f = seq_->RenderFrame(k);  // const and thread-safe; outside the lock
    std::lock_guard<std::mutex> lock(mutex_);
    frames_.push_back(f);
    while (frames_.size() > 4) frames_.pop_front();
    return f;
  }

 private:
  std::shared_ptr<const sim::SimulatedSequence> seq_;
  std::mutex mutex_;
  std::deque<sim::SimFrame> frames_;
};

}  // namespace

VioInput InputFromSequence(datasets::Sequence sequence) {
  auto seq = std::make_shared<const datasets::Sequence>(std::move(sequence));
  VioInput in;
  for (const datasets::FrameRecord& f : seq->frames) in.frame_t_ns.push_back(f.t_ns);
  FillCommon(seq->name, seq->camera, seq->imu, seq->imu_records, &in);
  in.ground_truth = seq->ground_truth;
  in.image = [s = seq.get()](size_t k) { return datasets::LoadFrameImage(*s, k); };
  in.owner = seq;
  return in;
}

double MedianImuPeriod(const std::vector<ImuSample>& samples) {
  if (samples.size() < 2) return 0.0;
  std::vector<int64_t> dt;
  dt.reserve(samples.size() - 1);
  for (size_t k = 1; k < samples.size(); ++k) dt.push_back(samples[k].t_ns - samples[k - 1].t_ns);
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2] * 1e-9;
}

VioInput InputFromSimulator(const std::string& preset, uint64_t seed, double duration_s,
                            const std::string& shared_data_dir) {
  sim::SuiteOptions so;
  so.seed = seed;
  so.duration_s = duration_s;
  so.shared_data_dir = shared_data_dir;
  auto s = std::make_shared<const sim::SimulatedSequence>(sim::MakeSuiteScenario(preset, so));
  VioInput in;
  for (size_t k = 0; k < s->num_frames(); ++k) in.frame_t_ns.push_back(s->ToNs(s->frame_time_s(k)));
  FillCommon(preset, s->camera_calibration(), s->imu_calibration(), s->imu_records(), &in);
  in.ground_truth = s->ground_truth();
  auto cache = std::make_shared<RenderCache>(s);
  in.image = [cache](size_t k) { return cache->Get(k).image; };
  in.depth_gt = [cache](size_t k) { return cache->Get(k).depth_m; };
  in.owner = s;
  return in;
}

}  // namespace mdevio::vio
