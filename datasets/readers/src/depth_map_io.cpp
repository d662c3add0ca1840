#include "mdevio/datasets/depth_map_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/npy.h"

namespace fs = std::filesystem;

namespace mdevio::datasets {
namespace {

void RequireFloatMat(const cv::Mat& m, const std::string& path) {
  if (m.empty() || m.type() != CV_32FC1)
    throw DatasetError(path, 0, "", "depth to write must be a non-empty CV_32FC1 matrix");
}

void CheckSize(const cv::Mat& m, const std::string& path, int w, int h) {
  if ((w > 0 && m.cols != w) || (h > 0 && m.rows != h))
    throw DatasetError(path, 0, "", "depth map is " + std::to_string(m.cols) + "x" +
                                        std::to_string(m.rows) + ", expected " +
                                        std::to_string(w) + "x" + std::to_string(h));
}

DepthFileFormat Resolve(const std::string& path, DepthFileFormat format) {
  if (format != DepthFileFormat::kAuto) return format;
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".npy") return DepthFileFormat::kNpy;
  if (ext == ".png") return DepthFileFormat::kPng16;
  throw DatasetError(path, 0, "", "unknown depth file extension '" + ext + "' (.npy or .png)");
}

bool IsDepthFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".npy" || ext == ".png";
}

// First run of digits in the file name, for numeric ordering ("10" after "9").
bool FirstNumber(const std::string& name, uint64_t* value) {
  const std::size_t b = name.find_first_of("0123456789");
  if (b == std::string::npos) return false;
  const std::size_t e = name.find_first_not_of("0123456789", b);
  const std::string digits = name.substr(b, e == std::string::npos ? std::string::npos : e - b);
  if (digits.size() > 19) return false;
  *value = std::stoull(digits);
  return true;
}

}  // namespace

cv::Mat ReadNpyDepth(const std::string& path) {
  const NpyArray a = ReadNpy(path);
  if (a.dtype != NpyDtype::kFloat32 && a.dtype != NpyDtype::kFloat16)
    throw DatasetError(path, 0, "descr",
                       "depth maps must be float32 ('<f4') or float16 ('<f2')");
  if (a.shape.size() != 2 || a.shape[0] == 0 || a.shape[1] == 0) {
    std::string s;
    for (std::size_t d : a.shape) s += (s.empty() ? "" : ", ") + std::to_string(d);
    throw DatasetError(path, 0, "shape", "depth maps must be 2-D (H, W), got (" + s + ")");
  }
  const int rows = static_cast<int>(a.shape[0]);
  const int cols = static_cast<int>(a.shape[1]);
  if (a.dtype == NpyDtype::kFloat32) {
    cv::Mat m(rows, cols, CV_32FC1);
    std::memcpy(m.data, a.data.data(), a.data.size());
    return m;
  }
  cv::Mat half(rows, cols, CV_16FC1);
  std::memcpy(half.data, a.data.data(), a.data.size());
  cv::Mat m;
  half.convertTo(m, CV_32F);
  return m;
}

void WriteNpyDepth(const std::string& path, const cv::Mat& depth, NpyFloat dtype) {
  RequireFloatMat(depth, path);
  const cv::Mat src = depth.isContinuous() ? depth : depth.clone();
  NpyArray a;
  a.shape = {static_cast<std::size_t>(src.rows), static_cast<std::size_t>(src.cols)};
  if (dtype == NpyFloat::kFloat32) {
    a.dtype = NpyDtype::kFloat32;
    a.data.assign(src.data, src.data + src.total() * 4);
  } else {
    a.dtype = NpyDtype::kFloat16;
    cv::Mat half;
    src.convertTo(half, CV_16F);
    a.data.assign(half.data, half.data + half.total() * 2);
  }
  WriteNpy(path, a);
}

namespace {

cv::Mat Png16ToDepth(const cv::Mat& raw, double scale, const std::string& path) {
  if (!(scale > 0)) throw DatasetError(path, 0, "png16_scale", "scale must be positive");
  if (raw.type() != CV_16UC1)
    throw DatasetError(path, 0, "", "expected a 1-channel 16-bit PNG depth map");
  cv::Mat m;
  raw.convertTo(m, CV_32F, scale);
  return m;
}

cv::Mat FloatBytesToDepth(const cv::Mat& rgba, const std::string& path) {
  if (rgba.type() != CV_8UC4)
    throw DatasetError(path, 0, "",
                       "expected a 4-channel 8-bit PNG whose pixels are float32 bytes");
  // OpenCV's channel order is the byte order TartanAir wrote (it saved with cv2.imwrite), so
  // the pixel bytes are reinterpreted as they are in memory.
  cv::Mat m(rgba.rows, rgba.cols, CV_32FC1);
  const cv::Mat src = rgba.isContinuous() ? rgba : rgba.clone();
  std::memcpy(m.data, src.data, src.total() * 4);
  return m;
}

}  // namespace

cv::Mat ReadPng16Depth(const std::string& path, double scale) {
  return Png16ToDepth(LoadImage(path, 0, 0, ImageColor::kUnchanged), scale, path);
}

void WritePng16Depth(const std::string& path, const cv::Mat& depth, double scale) {
  RequireFloatMat(depth, path);
  if (!(scale > 0)) throw DatasetError(path, 0, "png16_scale", "scale must be positive");
  cv::Mat raw(depth.rows, depth.cols, CV_16UC1);
  for (int r = 0; r < depth.rows; ++r) {
    for (int c = 0; c < depth.cols; ++c) {
      const float v = depth.at<float>(r, c);
      double q = 0;
      if (std::isfinite(v) && v > 0) q = std::round(v / scale);
      if (q > 65535)
        throw DatasetError(path, 0, "",
                           "value " + std::to_string(v) + " at (" + std::to_string(c) + ", " +
                               std::to_string(r) + ") exceeds the 16-bit range with scale " +
                               std::to_string(scale));
      raw.at<uint16_t>(r, c) = static_cast<uint16_t>(q);
    }
  }
  if (!cv::imwrite(path, raw)) throw DatasetError(path, 0, "", "cannot write PNG");
}

cv::Mat ReadPngFloat32BytesDepth(const std::string& path) {
  return FloatBytesToDepth(LoadImage(path, 0, 0, ImageColor::kUnchanged), path);
}

void WritePngFloat32BytesDepth(const std::string& path, const cv::Mat& depth) {
  RequireFloatMat(depth, path);
  const cv::Mat src = depth.isContinuous() ? depth : depth.clone();
  const cv::Mat bytes(src.rows, src.cols, CV_8UC4, const_cast<uchar*>(src.data));
  if (!cv::imwrite(path, bytes)) throw DatasetError(path, 0, "", "cannot write PNG");
}

cv::Mat ReadDepthMap(const std::string& path, const DepthSourceConfig& config, int w, int h) {
  cv::Mat m;
  const DepthFileFormat format = Resolve(path, config.format);
  if (config.format == DepthFileFormat::kAuto && format == DepthFileFormat::kPng16) {
    // A .png is either kind; its pixel type tells which (16UC1 or TartanGround's 8UC4).
    const cv::Mat raw = LoadImage(path, 0, 0, ImageColor::kUnchanged);
    m = raw.type() == CV_8UC4 ? FloatBytesToDepth(raw, path)
                              : Png16ToDepth(raw, config.png16_scale, path);
    CheckSize(m, path, w, h);
    return m;
  }
  switch (format) {
    case DepthFileFormat::kNpy: m = ReadNpyDepth(path); break;
    case DepthFileFormat::kPng16: m = ReadPng16Depth(path, config.png16_scale); break;
    case DepthFileFormat::kPngFloat32Bytes: m = ReadPngFloat32BytesDepth(path); break;
    case DepthFileFormat::kAuto: break;  // resolved above
  }
  CheckSize(m, path, w, h);
  return m;
}

int64_t TimestampFromFileName(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  std::size_t e = 0;
  while (e < name.size() && std::isdigit(static_cast<unsigned char>(name[e]))) ++e;
  if (e == 0 || e > 19)
    throw DatasetError(path, 0, "file name",
                       "no timestamp at the start of the name (expected <t_ns> or <s>.<frac>)");
  const int64_t integer = std::stoll(name.substr(0, e));
  // "<seconds>.<fraction>" only when digits follow the dot: "123.png" is 123 ns.
  if (e + 1 < name.size() && name[e] == '.' && std::isdigit(static_cast<unsigned char>(name[e + 1]))) {
    std::size_t f = e + 1;
    while (f < name.size() && std::isdigit(static_cast<unsigned char>(name[f]))) ++f;
    std::string frac = name.substr(e + 1, f - e - 1);
    if (frac.size() > 9)
      throw DatasetError(path, 0, "file name", "fraction of a second finer than 1 ns");
    frac.append(9 - frac.size(), '0');
    return integer * 1'000'000'000 + std::stoll(frac);
  }
  return integer;
}

void AttachDepthMaps(Sequence& seq, const DepthSourceConfig& config) {
  const std::string folder = ResolvePath(seq, config.folder);
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw DatasetError(folder, 0, "", "depth folder does not exist");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && IsDepthFile(entry.path())) files.push_back(entry.path());

  for (FrameRecord& f : seq.frames) f.depth_path.clear();
  if (config.match == DepthMatch::kIndex) {
    std::vector<std::pair<uint64_t, fs::path>> numbered;
    for (const fs::path& p : files) {
      uint64_t n = 0;
      if (!FirstNumber(p.filename().string(), &n))
        throw DatasetError(p.string(), 0, "file name", "no frame number in the name");
      numbered.emplace_back(n, p);
    }
    std::sort(numbered.begin(), numbered.end());
    for (std::size_t i = 1; i < numbered.size(); ++i)
      if (numbered[i].first == numbered[i - 1].first)
        throw DatasetError(numbered[i].second.string(), 0, "file name",
                           "same number as " + numbered[i - 1].second.string());
    if (config.require_every_frame && numbered.size() != seq.frames.size())
      throw DatasetError(folder, 0, "",
                         std::to_string(numbered.size()) + " depth files for " +
                             std::to_string(seq.frames.size()) + " frames (matching by index)");
    for (std::size_t i = 0; i < numbered.size() && i < seq.frames.size(); ++i)
      seq.frames[i].depth_path = numbered[i].second.string();
    return;
  }

  // By timestamp: each file goes to the nearest frame within the tolerance.
  std::vector<int64_t> frame_t(seq.frames.size());
  for (std::size_t i = 0; i < seq.frames.size(); ++i) frame_t[i] = seq.frames[i].t_ns;
  for (const fs::path& p : files) {
    const int64_t t = TimestampFromFileName(p.string());
    const auto it = std::lower_bound(frame_t.begin(), frame_t.end(), t);
    std::size_t best = seq.frames.size();
    int64_t best_dt = 0;
    for (auto c : {it, it == frame_t.begin() ? it : it - 1}) {
      if (c == frame_t.end()) continue;
      const int64_t dt = std::llabs(*c - t);
      if (best == seq.frames.size() || dt < best_dt) {
        best = static_cast<std::size_t>(c - frame_t.begin());
        best_dt = dt;
      }
    }
    if (best == seq.frames.size() || best_dt > config.max_time_difference_ns) continue;
    FrameRecord& f = seq.frames[best];
    if (!f.depth_path.empty())
      throw DatasetError(p.string(), 0, "file name",
                         "matches the same frame (t_ns " + std::to_string(f.t_ns) + ") as " +
                             f.depth_path);
    f.depth_path = p.string();
  }
  if (config.require_every_frame) {
    for (const FrameRecord& f : seq.frames)
      if (f.depth_path.empty())
        throw DatasetError(folder, 0, "",
                           "no depth map within " + std::to_string(config.max_time_difference_ns) +
                               " ns of frame t_ns " + std::to_string(f.t_ns));
  }
}

cv::Mat LoadFrameDepth(const Sequence& seq, std::size_t index, const DepthSourceConfig& config) {
  if (index >= seq.frames.size())
    throw DatasetError(seq.root, 0, "frames", "frame index " + std::to_string(index) +
                                                  " out of range");
  const FrameRecord& f = seq.frames[index];
  if (f.depth_path.empty())
    throw DatasetError(seq.root, 0, "depth_path",
                       "frame " + std::to_string(index) + " (t_ns " + std::to_string(f.t_ns) +
                           ") has no depth map");
  return ReadDepthMap(ResolvePath(seq, f.depth_path), config, seq.camera.width,
                      seq.camera.height);
}

}  // namespace mdevio::datasets
