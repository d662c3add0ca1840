// Images loaded on demand, with the size check every reader promises: readers return paths, and
// this is where the pixels come from.
#pragma once

#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

enum class ImageColor {
  kGray,       // CV_8UC1 (colour files are converted)
  kColor,      // CV_8UC3, BGR
  kUnchanged,  // as stored (bit depth and channels kept)
};

// Throws DatasetError if the file is missing, cannot be decoded, or is not
// expected_width x expected_height (a check is skipped when the expected value is <= 0).
// True when the bytes start like a PNG, JPEG, BMP, TIFF, PNM or WebP file: what LoadImage and
// the ROS image decoding let through to OpenCV (whose other decoders may abort on bad input).
bool HasKnownImageSignature(const unsigned char* data, std::size_t size);

cv::Mat LoadImage(const std::string& path, int expected_width, int expected_height,
                  ImageColor color = ImageColor::kGray);

// A path of a record, resolved against seq.root when it is relative.
std::string ResolvePath(const Sequence& seq, const std::string& path);

// The image of frame `index`, checked against seq.camera.width/height.
cv::Mat LoadFrameImage(const Sequence& seq, std::size_t index,
                       ImageColor color = ImageColor::kGray);

}  // namespace mdevio::datasets
