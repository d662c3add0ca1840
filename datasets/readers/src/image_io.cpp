#include "mdevio/datasets/image_io.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/m3ed_reader.h"

namespace mdevio::datasets {
bool HasKnownImageSignature(const unsigned char* data, std::size_t size) {
  // cv::imread / cv::imdecode pick their decoder by content, not by name, and some of Debian's
  // decoders abort the process on malformed input (GDCM asserts on a broken DICOM file: found
  // by fuzz_png_depth). Only the formats datasets use get through.
  const char* b = reinterpret_cast<const char*>(data);
  const std::size_t n = size;
  auto starts = [&](const char* sig, std::size_t len) {
    return n >= len && std::equal(sig, sig + len, b);
  };
  return starts("\x89PNG\r\n\x1a\n", 8) || starts("\xff\xd8\xff", 3) ||  // PNG, JPEG
         starts("BM", 2) || starts("II*\0", 4) || starts("MM\0*", 4) ||         // BMP, TIFF
         (n >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') ||                 // PNM
         (starts("RIFF", 4) && n >= 12 && std::equal(b + 8, b + 12, "WEBP"));     // WebP
}

namespace {

bool FileHasKnownImageSignature(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[12] = {};
  in.read(reinterpret_cast<char*>(b), sizeof(b));
  return HasKnownImageSignature(b, static_cast<std::size_t>(in.gcount()));
}

}  // namespace

cv::Mat LoadImage(const std::string& path, int expected_width, int expected_height,
                  ImageColor color) {
  if (IsHdf5ImageRef(path)) {
    cv::Mat image = LoadHdf5Image(path);
    if ((expected_width > 0 && image.cols != expected_width) ||
        (expected_height > 0 && image.rows != expected_height))
      throw DatasetError(path, 0, "", "image size differs from the calibration");
    if (color == ImageColor::kColor && image.channels() == 1)
      cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
    if (color == ImageColor::kGray && image.channels() == 3)
      cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
    return image;
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw DatasetError(path, 0, "", "image file does not exist");
  if (!FileHasKnownImageSignature(path))
    throw DatasetError(path, 0, "",
                       "not a PNG, JPEG, BMP, TIFF, PNM or WebP image (by its first bytes)");
  int flags = cv::IMREAD_GRAYSCALE;
  if (color == ImageColor::kColor) flags = cv::IMREAD_COLOR;
  if (color == ImageColor::kUnchanged) flags = cv::IMREAD_UNCHANGED;
  cv::Mat image;
  try {
    image = cv::imread(path, flags);
  } catch (const cv::Exception& e) {  // e.g. a header beyond OpenCV's size limits (fuzz_png_depth)
    throw DatasetError(path, 0, "", "cannot decode image (" + e.err + ")");
  }
  if (image.empty()) throw DatasetError(path, 0, "", "cannot decode image");
  if ((expected_width > 0 && image.cols != expected_width) ||
      (expected_height > 0 && image.rows != expected_height)) {
    throw DatasetError(path, 0, "",
                       "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                           ", expected " + std::to_string(expected_width) + "x" +
                           std::to_string(expected_height) + " (from the calibration)");
  }
  return image;
}

std::string ResolvePath(const Sequence& seq, const std::string& path) {
  const std::filesystem::path p(path);
  if (IsHdf5ImageRef(path) || p.is_absolute() || seq.root.empty()) return path;
  return (std::filesystem::path(seq.root) / p).string();
}

cv::Mat LoadFrameImage(const Sequence& seq, std::size_t index, ImageColor color) {
  if (index >= seq.frames.size())
    throw DatasetError(seq.root, 0, "frames",
                       "frame index " + std::to_string(index) + " out of range (" +
                           std::to_string(seq.frames.size()) + " frames)");
  return LoadImage(ResolvePath(seq, seq.frames[index].image_path), seq.camera.width,
                   seq.camera.height, color);
}

}  // namespace mdevio::datasets
