// EuRoC ASL folders (the layout of the EuRoC MAV dataset, also written by EurocWriter):
//   <root>/mav0/cam0/{data.csv, sensor.yaml, data/<t_ns>.png}
//   <root>/mav0/imu0/{data.csv, sensor.yaml}
//   <root>/mav0/state_groundtruth_estimate0/data.csv   (optional)
// Timestamps are int64 nanoseconds. The body frame is EuRoC's B (the IMU frame of V1/V2/MH).
#pragma once

#include <string>

#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

struct EurocReaderOptions {
  std::string camera_folder = "cam0";
  std::string imu_folder = "imu0";
  std::string ground_truth_folder = "state_groundtruth_estimate0";
  bool require_ground_truth = false;
  bool check_image_files_exist = true;  // one stat per frame: cheap
  // The first image is always decoded and checked against the yaml resolution; this decodes
  // every image (slow on long sequences).
  bool check_all_image_sizes = false;
};

// `root` is the folder that holds mav0/ (or mav0/ itself). Paths in the result are absolute.
// Images are not loaded (use LoadFrameImage). Throws DatasetError naming file, line and field
// on: missing files or keys, missing columns, non-numeric fields, non-increasing or duplicate
// timestamps, missing image files, an image size that differs from sensor.yaml.
Sequence ReadEuroc(const std::string& root, const EurocReaderOptions& options = {});

}  // namespace mdevio::datasets
