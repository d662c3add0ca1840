// Fault injection for mdevio_vio (`--fault NAME[=VALUE]`, repeatable; docs/reliability.md):
// sensor and depth faults applied to a sequence before it reaches the pipeline, so that a test
// or a user can see what the estimator does when frames drop, the IMU stops for a while, the
// accelerometer bias jumps, the camera goes black or blurs, or the depth network misbehaves.
//
//   drop_frames=P          each frame dropped with probability P (seeded), never the first
//   imu_gap=T:D            IMU samples in [T, T + D) s after the first frame removed
//   acc_bias_step=T:B      B m/s^2 added to every accelerometer axis from T s on
//   black_frame=T          the frame nearest T s is all black
//   blur=T:D[:L]           frames in [T, T + D) s blurred by an L px linear motion kernel (25)
//   depth_nan=P            a depth map becomes all NaN with probability P (default 1)
//   depth_garbage=P        ... uniform noise, unrelated to the scene, with probability P
//   depth_throw=P          the provider throws with probability P
//   depth_slow=F           the provider takes F times its latency (offline: in dataset time)
//
// Times are relative to the first frame. Faults are deterministic given --seed.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mdevio/depth/depth_provider.h"
#include "vio_input.h"

namespace mdevio::vio {

struct FaultSpec {
  double drop_frames = 0.0;
  double imu_gap_at_s = -1.0, imu_gap_s = 0.0;
  double acc_bias_step_at_s = -1.0, acc_bias_step = 0.0;
  double black_frame_at_s = -1.0;
  double blur_at_s = -1.0, blur_s = 0.0;
  int blur_length_px = 25;
  double depth_nan = 0.0, depth_garbage = 0.0, depth_throw = 0.0;
  double depth_slow = 1.0;

  bool any() const;
  bool any_depth() const { return depth_nan > 0 || depth_garbage > 0 || depth_throw > 0; }
  // One line per active fault, for the run's log.
  std::string Describe() const;
};

// Parses `--fault` arguments; throws std::invalid_argument naming the argument and the field.
FaultSpec ParseFaults(const std::vector<std::string>& args);

// What ApplyFaults changed (printed in the run summary).
struct FaultCounts {
  int frames_dropped = 0;
  int imu_samples_removed = 0;
  int black_frames = 0;
  int blurred_frames = 0;
};

// Applies the sensor faults to `input` in place (frames, IMU, images).
FaultCounts ApplyFaults(const FaultSpec& spec, uint64_t seed, VioInput* input);

// Wraps a depth provider with the depth faults (returns `inner` itself when there are none).
std::unique_ptr<depth::DepthProvider> WithDepthFaults(const FaultSpec& spec, uint64_t seed,
                                                      std::unique_ptr<depth::DepthProvider> inner);

}  // namespace mdevio::vio
