// Precomputed depth maps from disk (network outputs exported offline, or ground truth), matched to
// frames by the timestamp in the file name: the way to run a network this machine cannot run
// (docs/depth.md) and the way to make runs exactly repeatable across machines.
//
// At construction the folder is indexed once: every *.npy / *.png file (other files are ignored)
// must carry a stamp in its name ("<t_ns>.npy" or "<seconds>.<fraction>.png", see
// datasets::TimestampFromFileName), no two files may carry the same stamp. Predict(image, t)
// loads the file whose stamp is nearest to t if it is within source.max_time_difference_ns;
// with none, it returns an empty map with `error` set (counted in skipped_frames()), or throws
// when source.require_every_frame is set. Formats: float32/float16 .npy, 16-bit PNG (times
// source.png16_scale), TartanGround's float-bytes PNG (datasets/depth_map_io.h).
//
// Example:
//   FileDepthProviderOptions o;
//   o.folder = "/data/V1_01_easy/mav0/depth_vda";
//   o.source.require_every_frame = false;  // a map every other frame is fine
//   o.kind = DepthKind::kInverse;          // the files hold network output
//   o.latency_s = 0.044;                   // simulate the network's latency in offline runs
//   o.image_size = {752, 480};
//   FileDepthProvider provider(o);
//
// Thread safety: one thread at a time (the index is read-only after construction; the skip
// counter is not synchronized).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/depth/depth_provider.h"

namespace mdevio::depth {

struct FileDepthProviderOptions {
  std::string folder;  // the maps; absolute or relative to the working directory
  // How to read and match: format, png16_scale, max_time_difference_ns, require_every_frame.
  // Not used: source.folder (`folder` above is the one), source.kind (see `kind`); source.match
  // must stay kTimestampInFileName (an index cannot be matched behind a worker that drops frames).
  datasets::DepthSourceConfig source;
  DepthKind kind = DepthKind::kInverse;  // what the files hold, reported with every map
  double latency_s = 0.0;  // what latency_s() reports (the worker simulates it offline)
  // Expected map size; a zero or negative width/height skips the check (maps of another size
  // with the image's aspect ratio are accepted, see depth_map.h).
  cv::Size image_size{0, 0};

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

class FileDepthProvider : public DepthProvider {
 public:
  // Validates and indexes the folder. Throws std::invalid_argument for bad options and
  // std::runtime_error naming the folder or file for a missing folder, a folder without depth
  // files, a name without a stamp, or two files with one stamp.
  explicit FileDepthProvider(const FileDepthProviderOptions& options);

  // Throws std::runtime_error naming the file for a corrupt or wrong-size file, and naming the
  // frame when it has no map and require_every_frame is set.
  DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override;
  std::string name() const override { return name_; }  // "files:" + the folder's name
  double latency_s() const override { return options_.latency_s; }

  // The indexed files, sorted by stamp.
  const std::vector<std::pair<int64_t, std::string>>& files() const { return files_; }
  // Frames answered with an empty map because no file matched.
  int64_t skipped_frames() const { return skipped_frames_; }

 private:
  FileDepthProviderOptions options_;
  std::string name_;
  std::vector<std::pair<int64_t, std::string>> files_;  // (t_ns, path), sorted
  int64_t skipped_frames_ = 0;
};

}  // namespace mdevio::depth
