// Writes a sequence in the EuRoC ASL layout, streaming (frame by frame, as a simulator produces
// it) or from a whole Sequence, so that EuRoC readers (VINS-Mono, OpenVINS, Kimera, ours) read it
// unchanged:
//   <root>/mav0/cam0/{data.csv, sensor.yaml, data/<t_ns>.png}
//   <root>/mav0/imu0/{data.csv, sensor.yaml}
//   <root>/mav0/state_groundtruth_estimate0/{data.csv, sensor.yaml}   (if ground truth is added)
//   <root>/mav0/<extra>/{data.csv, data/<t_ns>.<ext>}                  (per-frame extras: depth)
// csv headers and yaml keys are those of the real EuRoC files; numbers are written in the
// shortest text that reads back to the identical double.
//
// Thread safety: none; one writer per thread.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

struct EurocWriterOptions {
  std::string camera_folder = "cam0";
  std::string imu_folder = "imu0";
  std::string ground_truth_folder = "state_groundtruth_estimate0";
  std::string camera_comment = "MDE-VIO camera";
  std::string imu_comment = "MDE-VIO IMU";
  // Refuse to write into an existing mav0/ unless set (then files are overwritten in place;
  // stale files from an earlier, longer run are not deleted).
  bool overwrite = false;
};

// How a per-frame depth extra is stored.
enum class DepthWriteFormat { kNpyFloat32, kNpyFloat16, kPng16, kPngFloat32Bytes };

class EurocWriter {
 public:
  // Creates the folders and writes both sensor.yaml files. Throws DatasetError.
  EurocWriter(const std::string& root, const CameraCalibration& camera,
              const ImuCalibration& imu, const EurocWriterOptions& options = {});
  ~EurocWriter();  // closes; errors on close are only reported by an explicit Close()
  EurocWriter(const EurocWriter&) = delete;
  EurocWriter& operator=(const EurocWriter&) = delete;

  // An 8-bit image of the calibrated size, 1 or 3 channels, saved losslessly as
  // data/<t_ns>.png. Timestamps must increase. Returns the path written.
  std::string AddFrame(int64_t t_ns, const cv::Mat& image);
  // Copies an existing image file (PNG: bytes copied; other formats re-encoded to PNG).
  std::string AddFrameFromFile(int64_t t_ns, const std::string& image_path);
  void AddImu(const ImuRecord& record);
  void AddGroundTruth(const GroundTruthRecord& record);

  // Per-frame extra data in mav0/<folder>/ with its own data.csv ("#timestamp [ns],filename"),
  // e.g. "depth0" for ground-truth depth or "depth_vda" for a simulated network. `depth` is
  // CV_32FC1. Timestamps must increase within a folder. Returns the path written.
  std::string AddDepth(const std::string& folder, int64_t t_ns, const cv::Mat& depth,
                       DepthWriteFormat format, double png16_scale = 0.001);
  // Copies an existing depth file of any supported format into mav0/<folder>/.
  std::string AddDepthFromFile(const std::string& folder, int64_t t_ns,
                               const std::string& depth_path);

  // Flushes and closes every file; throws DatasetError if a write failed. Idempotent.
  void Close();

  const std::string& mav0() const { return mav0_; }

 private:
  struct Stream {
    std::string path;
    std::ofstream out;
    int64_t last_t_ns = 0;
    bool has_last = false;
  };
  Stream& OpenStream(const std::string& key, const std::string& folder,
                     const std::string& header);
  Stream& ExtraStream(const std::string& folder);
  static void CheckTime(Stream& s, int64_t t_ns);

  std::string mav0_;
  EurocWriterOptions options_;
  CameraCalibration camera_;
  std::map<std::string, std::unique_ptr<Stream>> streams_;
  bool closed_ = false;
};

// Writes a whole Sequence: images copied from their files, depth maps (FrameRecord::depth_path)
// copied into mav0/<depth_folder>/ when any frame has one.
void WriteEuroc(const Sequence& seq, const std::string& root,
                const EurocWriterOptions& options = {},
                const std::string& depth_folder = "depth0");

}  // namespace mdevio::datasets
