// A simulated sequence generated on the fly, without touching disk: IMU and ground truth are
// simulated at construction (cheap), frames are rendered on request. The project's demo and
// the EuRoC output (sequence_output.h) both consume this.
//
// Thread safety: RenderFrame() is const and may run concurrently; Next() is stateful (it
// drives the depth networks, which must see frames in order) and belongs to one thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "mdevio/datasets/sequence.h"
#include "mdevio/simulator/scenario.h"

namespace mdevio::sim {

class SimulatedDepthNetwork;

struct SimFrame {
  size_t index = 0;
  double t_s = 0;   // scenario time (0 = start of the trajectory)
  int64_t t_ns = 0;  // start_ns + t_s (mid-exposure)
  cv::Mat image;     // CV_8U
  cv::Mat depth_m;   // CV_32F ground-truth z-depth, 0 = no hit
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_w_c = Eigen::Isometry3d::Identity();
  // Simulated networks (relative inverse depth, CV_32F); filled by Next() only, and only when
  // the simulator was built with simulated_depth_network.
  cv::Mat stable_inv_depth, flicker_inv_depth;
  // Wall-clock cost of producing this frame (published per stage; not part of the data).
  double render_ms = 0, network_ms = 0;
};

struct NetworkInfo {
  std::string name;
  double latency_s = 0;
};

class SimulatedSequence {
 public:
  explicit SimulatedSequence(Scenario scenario);
  ~SimulatedSequence();
  SimulatedSequence(const SimulatedSequence&) = delete;
  SimulatedSequence& operator=(const SimulatedSequence&) = delete;

  const Scenario& scenario() const { return scenario_; }
  datasets::CameraCalibration camera_calibration() const;
  datasets::ImuCalibration imu_calibration() const;

  const std::vector<SimulatedImuSample>& imu_samples() const { return imu_; }
  std::vector<datasets::ImuRecord> imu_records() const;
  std::vector<datasets::GroundTruthRecord> ground_truth() const;  // one per IMU sample

  size_t num_frames() const { return num_frames_; }
  double frame_time_s(size_t k) const;
  int64_t ToNs(double t_s) const;

  // Deterministic random access: the same k gives the same image (noise seeded by k).
  SimFrame RenderFrame(size_t k) const;

  // Sequential access with the simulated networks: false after the last frame.
  bool Next(SimFrame* frame);
  bool has_networks() const;
  std::vector<NetworkInfo> networks() const;

 private:
  Scenario scenario_;
  Renderer renderer_;
  std::vector<SimulatedImuSample> imu_;
  size_t num_frames_ = 0;
  size_t frame_stride_ = 1;  // IMU samples per frame
  size_t first_frame_sample_ = 0;
  size_t next_ = 0;
  std::unique_ptr<SimulatedDepthNetwork> stable_, flicker_;
};

}  // namespace mdevio::sim
