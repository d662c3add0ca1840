// The named suite of simulated sequences that later issues evaluate on (docs/simulator.md).
// Each preset fixes world, trajectory, camera rate, sensor and IMU; SuiteOptions may shorten
// or lengthen it and change the seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mdevio/simulator/scenario.h"

namespace mdevio::sim {

struct SuiteOptions {
  uint64_t seed = 1;
  double duration_s = 0;  // 0: the preset's duration
  std::string shared_data_dir = "../shared/data";  // for euroc_mav (real MAV motion)
  int render_threads = 1;
};

struct SuiteEntry {
  std::string name;
  double duration_s;
  std::string stresses;  // what the sequence is meant to stress
};

const std::vector<SuiteEntry>& SuiteEntries();

// Throws std::invalid_argument for an unknown name (listing the known ones) and
// std::runtime_error when euroc_mav cannot find its trajectory file.
Scenario MakeSuiteScenario(const std::string& name, const SuiteOptions& options = {});

}  // namespace mdevio::sim
