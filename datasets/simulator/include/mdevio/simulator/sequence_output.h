// Writes a simulated sequence to disk in EuRoC format (through datasets::EurocWriter), so other
// VIO systems read images and IMU unchanged, plus:
//   mav0/depth0/          ground-truth z-depth per frame, float32 .npy (metres, 0 = no hit)
//   mav0/depth_stable/    simulated "stable" network, float32 .npy relative inverse depth
//   mav0/depth_flicker/   simulated "flicker" network, same format
//   mav0/depth_networks.yaml   per network: folder, model name, latency_s, kind
//   mav0/simulation.yaml       scenario name, description, seed, duration, calibration notes
#pragma once

#include <functional>
#include <string>

#include "mdevio/simulator/simulated_sequence.h"

namespace mdevio::sim {

struct OutputOptions {
  bool write_depth = true;
  bool write_networks = true;  // only if the simulator was built with the network model
  bool overwrite = false;
  // Called after each frame (frame index, frame count), e.g. for progress output.
  std::function<void(size_t, size_t)> progress;
};

struct OutputStats {
  size_t frames = 0;
  size_t imu_samples = 0;
  double seconds_total = 0;
  double seconds_render = 0;    // images and ground-truth depth
  double seconds_networks = 0;  // simulated depth networks
};

// root: the folder that will hold mav0/. Consumes the sequence's Next() stream from its
// current position. Throws datasets::DatasetError / std::runtime_error naming the file.
OutputStats WriteSimulatedEuroc(SimulatedSequence& sequence, const std::string& root,
                                const OutputOptions& options = {});

}  // namespace mdevio::sim
