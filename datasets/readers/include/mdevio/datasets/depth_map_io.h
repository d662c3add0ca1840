// Per-frame depth maps on disk: ground truth or network output, as float32/float16 .npy, 16-bit
// PNG with a scale factor, or TartanGround's 4-channel PNG holding float32 bytes. Maps are
// matched to frames by the timestamp in the file name or by index, and loaded on demand as
// CV_32FC1. Values are returned as stored; DepthKind says what they mean.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

enum class DepthFileFormat {
  kAuto,              // .npy -> kNpy; .png -> kPng16 or kPngFloat32Bytes by its pixel type
  kNpy,               // 2-D '<f4' or '<f2', C order
  kPng16,             // 1-channel 16-bit PNG; value = raw * png16_scale, raw 0 = no value
  kPngFloat32Bytes,   // 4-channel 8-bit PNG whose pixel bytes are a little-endian float32
};

enum class DepthKind {
  kMetricDepth,           // z along the optical axis, metres
  kRelativeInverseDepth,  // network output: inverse depth up to an unknown scale and shift
};

enum class DepthMatch {
  kTimestampInFileName,  // "<t_ns>.ext" or "<seconds>.<fraction>.ext" (leading number)
  kIndex,                // the k-th file (numeric order of the first number in the name) is frame k
};

struct DepthSourceConfig {
  std::string folder;  // absolute, or relative to Sequence::root
  DepthFileFormat format = DepthFileFormat::kAuto;
  DepthKind kind = DepthKind::kMetricDepth;
  DepthMatch match = DepthMatch::kTimestampInFileName;
  double png16_scale = 0.001;  // metric depth in mm by default
  int64_t max_time_difference_ns = 1'000'000;  // timestamp match tolerance (1 ms)
  bool require_every_frame = true;  // an error when a frame has no map
};

// Raw readers and writers, all CV_32FC1 in memory. Throw DatasetError on bad input.
cv::Mat ReadNpyDepth(const std::string& path);  // '<f4' or '<f2', shape (H, W)
enum class NpyFloat { kFloat32, kFloat16 };
void WriteNpyDepth(const std::string& path, const cv::Mat& depth, NpyFloat dtype);
cv::Mat ReadPng16Depth(const std::string& path, double scale);
// raw = round(value / scale); non-finite or non-positive values become 0 (no value); values
// beyond 65535 * scale are an error, not a silent clamp.
void WritePng16Depth(const std::string& path, const cv::Mat& depth, double scale);
cv::Mat ReadPngFloat32BytesDepth(const std::string& path);
void WritePngFloat32BytesDepth(const std::string& path, const cv::Mat& depth);

// Reads any of the formats (format kAuto: by extension) and checks the size (skipped when an
// expected value is <= 0).
cv::Mat ReadDepthMap(const std::string& path, const DepthSourceConfig& config,
                     int expected_width = 0, int expected_height = 0);

// Fills FrameRecord::depth_path for every frame from the files (*.npy, *.png) in config.folder.
// Errors: folder missing, two files for one frame, unparsable names, and (if
// require_every_frame) frames without a map or a file count that differs from the frame count.
void AttachDepthMaps(Sequence& seq, const DepthSourceConfig& config);

// The depth map of frame `index`, checked against the camera size.
cv::Mat LoadFrameDepth(const Sequence& seq, std::size_t index, const DepthSourceConfig& config);

// The leading number of a file name as nanoseconds: "1403715273262142976.png" (integer ns) or
// "1403715273.262143.npy" (decimal seconds, exact to 1 ns). Throws DatasetError if none.
int64_t TimestampFromFileName(const std::string& path);

}  // namespace mdevio::datasets
