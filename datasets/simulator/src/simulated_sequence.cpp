#include "mdevio/simulator/simulated_sequence.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mdevio/simulator/simulated_depth_network.h"

namespace mdevio::sim {
namespace {

Eigen::Isometry3d ToIsometry(const TrajectoryState& s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = s.q_w_b.toRotationMatrix();
  T.translation() = s.p_w_b;
  return T;
}

}  // namespace

SimulatedSequence::SimulatedSequence(Scenario scenario)
    : scenario_(std::move(scenario)), renderer_(scenario_.camera, scenario_.render) {
  if (!scenario_.world || !scenario_.trajectory) {
    throw std::invalid_argument("SimulatedSequence '" + scenario_.name + "': world and trajectory are required");
  }
  const double ratio = scenario_.imu.rate_hz / scenario_.camera_rate_hz;
  if (!(scenario_.camera_rate_hz > 0) || std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1) {
    throw std::invalid_argument("SimulatedSequence '" + scenario_.name + "': camera_rate_hz (" +
                                std::to_string(scenario_.camera_rate_hz) + ") must divide imu.rate_hz (" +
                                std::to_string(scenario_.imu.rate_hz) + ")");
  }
  if (scenario_.sensor.blur_subframes < 1) {
    throw std::invalid_argument("SimulatedSequence '" + scenario_.name + "': sensor.blur_subframes must be >= 1");
  }
  frame_stride_ = static_cast<size_t>(std::llround(ratio));
  imu_ = SimulateImu(*scenario_.trajectory, scenario_.imu);
  // The first exposure must start inside the trajectory.
  const double half_exposure = scenario_.sensor.blur_subframes > 1 ? 0.5 * scenario_.sensor.exposure_s : 0.0;
  first_frame_sample_ = static_cast<size_t>(std::ceil(half_exposure * scenario_.imu.rate_hz - 1e-9));
  const double t_last = scenario_.trajectory->duration_s() - half_exposure;
  for (size_t k = first_frame_sample_; k < imu_.size() && imu_[k].t_s <= t_last + 1e-12; k += frame_stride_) {
    ++num_frames_;
  }
  stable_ = std::make_unique<SimulatedDepthNetwork>(StableModel(), scenario_.seed * 2 + 11);
  flicker_ = std::make_unique<SimulatedDepthNetwork>(FlickerModel(), scenario_.seed * 2 + 12);
}

SimulatedSequence::~SimulatedSequence() = default;

datasets::CameraCalibration SimulatedSequence::camera_calibration() const {
  datasets::CameraCalibration c;
  c.camera_model = "pinhole";
  c.distortion_model = "none";  // rendered undistorted
  c.distortion = {0.0, 0.0, 0.0, 0.0};
  c.width = scenario_.camera.width;
  c.height = scenario_.camera.height;
  c.fx = scenario_.camera.fx;
  c.fy = scenario_.camera.fy;
  c.cx = scenario_.camera.cx;
  c.cy = scenario_.camera.cy;
  c.T_b_c = scenario_.T_b_c;
  c.rate_hz = scenario_.camera_rate_hz;
  return c;
}

datasets::ImuCalibration SimulatedSequence::imu_calibration() const {
  datasets::ImuCalibration c;
  c.acc_n = scenario_.imu.acc_n;
  c.gyr_n = scenario_.imu.gyr_n;
  c.acc_w = scenario_.imu.acc_w;
  c.gyr_w = scenario_.imu.gyr_w;
  c.rate_hz = scenario_.imu.rate_hz;
  c.T_b_i = Eigen::Isometry3d::Identity();
  return c;
}

int64_t SimulatedSequence::ToNs(double t_s) const { return scenario_.start_ns + std::llround(t_s * 1e9); }

std::vector<datasets::ImuRecord> SimulatedSequence::imu_records() const {
  std::vector<datasets::ImuRecord> out;
  out.reserve(imu_.size());
  for (const SimulatedImuSample& s : imu_) {
    datasets::ImuRecord r;
    r.t_ns = ToNs(s.t_s);
    r.acc = s.acc;
    r.gyr = s.gyr;
    out.push_back(r);
  }
  return out;
}

std::vector<datasets::GroundTruthRecord> SimulatedSequence::ground_truth() const {
  std::vector<datasets::GroundTruthRecord> out;
  out.reserve(imu_.size());
  for (const SimulatedImuSample& s : imu_) {
    datasets::GroundTruthRecord g;
    g.t_ns = ToNs(s.t_s);
    g.p_w_b = s.truth.p_w_b;
    g.q_w_b = s.truth.q_w_b;
    g.v_w = s.truth.v_w;
    g.ba = s.ba;
    g.bg = s.bg;
    out.push_back(g);
  }
  return out;
}

double SimulatedSequence::frame_time_s(size_t k) const {
  if (k >= num_frames_) {
    throw std::out_of_range("SimulatedSequence: frame " + std::to_string(k) + " of " + std::to_string(num_frames_));
  }
  return imu_[first_frame_sample_ + k * frame_stride_].t_s;
}

SimFrame SimulatedSequence::RenderFrame(size_t k) const {
  SimFrame f;
  f.index = k;
  f.t_s = frame_time_s(k);
  f.t_ns = ToNs(f.t_s);
  f.T_w_b = ToIsometry(imu_[first_frame_sample_ + k * frame_stride_].truth);
  f.T_w_c = f.T_w_b * scenario_.T_b_c;
  const World& world = *scenario_.world;
  cv::Mat radiance;
  const SensorOptions& so = scenario_.sensor;
  if (so.blur_subframes > 1 && so.exposure_s > 0) {
    // Motion blur: mean radiance over the exposure, centred on the frame time.
    radiance = cv::Mat::zeros(scenario_.camera.height, scenario_.camera.width, CV_32F);
    for (int i = 0; i < so.blur_subframes; ++i) {
      const double t = f.t_s + so.exposure_s * ((i + 0.5) / so.blur_subframes - 0.5);
      radiance += renderer_.RenderRadiance(world, ToIsometry(scenario_.trajectory->Evaluate(t)) * scenario_.T_b_c);
    }
    radiance /= so.blur_subframes;
  } else {
    radiance = renderer_.RenderRadiance(world, f.T_w_c);
  }
  f.depth_m = renderer_.RenderDepth(world, f.T_w_c);
  f.image = ExposeImage(radiance, so, scenario_.seed * 0x9E3779B97F4A7C15ULL + k + 1);
  return f;
}

bool SimulatedSequence::Next(SimFrame* frame) {
  if (next_ >= num_frames_) return false;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  *frame = RenderFrame(next_++);
  const auto t1 = Clock::now();
  frame->render_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  frame->stable_inv_depth = stable_->Predict(frame->depth_m, frame->image);
  frame->flicker_inv_depth = flicker_->Predict(frame->depth_m, frame->image);
  frame->network_ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
  return true;
}

bool SimulatedSequence::has_networks() const { return stable_ != nullptr; }

std::vector<NetworkInfo> SimulatedSequence::networks() const {
  std::vector<NetworkInfo> out;
  out.push_back({"stable", stable_->model().latency_s});
  out.push_back({"flicker", flicker_->model().latency_s});
  return out;
}

}  // namespace mdevio::sim
