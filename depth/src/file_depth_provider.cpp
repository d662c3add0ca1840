#include "mdevio/depth/file_depth_provider.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

#include "mdevio/frontend/depth_map.h"

namespace mdevio::depth {
namespace {

namespace fs = std::filesystem;

bool IsDepthFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".npy" || ext == ".png";
}

}  // namespace

void FileDepthProviderOptions::Validate() const {
  const std::string p = "FileDepthProviderOptions.";
  if (folder.empty()) throw std::invalid_argument(p + "folder is empty");
  if (!std::isfinite(latency_s) || latency_s < 0)
    throw std::invalid_argument(p + "latency_s must be finite and >= 0, got " +
                                std::to_string(latency_s));
  if (source.max_time_difference_ns < 0)
    throw std::invalid_argument(p + "source.max_time_difference_ns must be >= 0, got " +
                                std::to_string(source.max_time_difference_ns));
  if (!std::isfinite(source.png16_scale) || source.png16_scale <= 0)
    throw std::invalid_argument(p + "source.png16_scale must be finite and > 0, got " +
                                std::to_string(source.png16_scale));
  if (source.match != datasets::DepthMatch::kTimestampInFileName)
    throw std::invalid_argument(p + "source.match must be kTimestampInFileName (frames reach a "
                                "provider by stamp; the worker may drop some, so an index "
                                "cannot be matched)");
}

FileDepthProvider::FileDepthProvider(const FileDepthProviderOptions& options)
    : options_(options) {
  options_.Validate();
  const fs::path folder(options_.folder);
  name_ = "files:" + (folder.filename().empty() ? folder.parent_path().filename().string()
                                                : folder.filename().string());
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw std::runtime_error(name_ + ": depth folder " + options_.folder + " does not exist");
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || !IsDepthFile(entry.path())) continue;
    int64_t t = 0;
    try {
      t = datasets::TimestampFromFileName(entry.path().string());
    } catch (const std::exception& e) {
      throw std::runtime_error(name_ + ": no timestamp in the name of " + entry.path().string() +
                               " (" + e.what() + ")");
    }
    files_.emplace_back(t, entry.path().string());
  }
  if (files_.empty())
    throw std::runtime_error(name_ + ": no .npy or .png depth files in " + options_.folder);
  std::sort(files_.begin(), files_.end());
  for (std::size_t i = 1; i < files_.size(); ++i)
    if (files_[i].first == files_[i - 1].first)
      throw std::runtime_error(name_ + ": " + files_[i].second + " and " + files_[i - 1].second +
                               " carry the same timestamp " + std::to_string(files_[i].first));
}

DepthPrediction FileDepthProvider::Predict(const cv::Mat& image, int64_t t_ns) {
  DepthPrediction p;
  p.t_ns = t_ns;
  p.kind = options_.kind;
  // The nearest stamp: the first at or after t, or the one before it.
  const auto it = std::lower_bound(files_.begin(), files_.end(), std::make_pair(t_ns, std::string()),
                                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const std::pair<int64_t, std::string>* best = nullptr;
  if (it != files_.end()) best = &*it;
  if (it != files_.begin()) {
    const auto& prev = *(it - 1);
    if (!best || t_ns - prev.first <= best->first - t_ns) best = &prev;
  }
  const int64_t dt = best ? std::llabs(best->first - t_ns) : 0;
  if (!best || dt > options_.source.max_time_difference_ns) {
    const std::string why = name_ + ": no depth map within " +
                            std::to_string(options_.source.max_time_difference_ns) +
                            " ns of frame t_ns " + std::to_string(t_ns) + " in " +
                            options_.folder;
    if (options_.source.require_every_frame) throw std::runtime_error(why);
    ++skipped_frames_;
    p.error = why;
    return p;
  }
  try {
    p.map = datasets::ReadDepthMap(best->second, options_.source, options_.image_size.width,
                                   options_.image_size.height);
    if (!image.empty()) CheckDepthMap(p.map, image.size(), name_.c_str());
  } catch (const std::exception& e) {
    throw std::runtime_error(name_ + ": cannot use " + best->second + " for frame t_ns " +
                             std::to_string(t_ns) + ": " + e.what());
  }
  return p;
}

}  // namespace mdevio::depth
