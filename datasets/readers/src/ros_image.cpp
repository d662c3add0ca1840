#include "mdevio/datasets/ros_image.h"

#include "mdevio/datasets/image_io.h"

#include <cstdio>
#include <cstring>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

[[noreturn]] void Fail(const RosMessageRef& ref, const std::string& problem) {
  throw DatasetError(ref.source, 0, "", DescribeRosMessage(ref) + ": " + problem);
}

// To the requested colour; `bgr` is a 1-, 3- or 4-channel 8-bit image in BGR(A) order.
cv::Mat ToColor(const cv::Mat& bgr, ImageColor color) {
  cv::Mat out;
  const int ch = bgr.channels();
  if (color == ImageColor::kGray) {
    if (ch == 1) return bgr;
    cv::cvtColor(bgr, out, ch == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    return out;
  }
  if (color == ImageColor::kColor) {
    if (ch == 3) return bgr;
    cv::cvtColor(bgr, out, ch == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
    return out;
  }
  return bgr;
}

}  // namespace

std::string DescribeRosMessage(const RosMessageRef& ref) {
  char stamp[64];
  std::snprintf(stamp, sizeof(stamp), "%.9f", ref.stamp_ns * 1e-9);
  return "topic '" + ref.topic + "' message " + std::to_string(ref.index) + " (stamp " + stamp +
         " s)";
}

cv::Mat DecodeRosImage(const RosRawImage& msg, ImageColor color, const RosMessageRef& ref) {
  const std::string& e = msg.encoding;
  int channels = 0;
  bool swap_rb = false;
  if (e == "mono8" || e == "8UC1") channels = 1;
  else if (e == "bgr8" || e == "8UC3") channels = 3;
  else if (e == "rgb8") channels = 3, swap_rb = true;
  else if (e == "bgra8" || e == "8UC4") channels = 4;
  else if (e == "rgba8") channels = 4, swap_rb = true;
  else
    Fail(ref, "image encoding '" + e + "' is not supported (8-bit only: mono8, bgr8, rgb8, "
              "bgra8, rgba8, or a sensor_msgs/CompressedImage topic)");
  if (msg.width == 0 || msg.height == 0) Fail(ref, "the image is empty (width or height 0)");
  const size_t row = static_cast<size_t>(msg.width) * channels;
  if (msg.step < row)
    Fail(ref, "step " + std::to_string(msg.step) + " is less than width x channels (" +
                  std::to_string(row) + ") for " + e);
  const size_t needed = static_cast<size_t>(msg.step) * (msg.height - 1) + row;
  if (msg.data == nullptr || msg.size < needed)
    Fail(ref, "data holds " + std::to_string(msg.size) + " bytes, " + std::to_string(msg.width) +
                  "x" + std::to_string(msg.height) + " " + e + " with step " +
                  std::to_string(msg.step) + " needs " + std::to_string(needed));
  // A view of the rows (padding skipped), then one copy into the owned result.
  const cv::Mat view(static_cast<int>(msg.height), static_cast<int>(msg.width),
                     CV_8UC(channels), const_cast<uint8_t*>(msg.data), msg.step);
  cv::Mat bgr;
  if (swap_rb) cv::cvtColor(view, bgr, channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_RGBA2BGRA);
  else bgr = view.clone();
  return ToColor(bgr, color);
}

cv::Mat DecodeRosCompressedImage(const std::string& format, const uint8_t* data, size_t size,
                                 ImageColor color, const RosMessageRef& ref) {
  if (format.find("compressedDepth") != std::string::npos)
    Fail(ref, "CompressedImage format '" + format + "' (a depth image) is not supported: the "
              "image topic must hold camera images");
  if (data == nullptr || size == 0) Fail(ref, "CompressedImage has no data (format '" + format +
                                              "')");
  if (!HasKnownImageSignature(data, size))
    Fail(ref, "CompressedImage data is not a PNG, JPEG, BMP, TIFF, PNM or WebP image (format '" +
                  format + "')");
  const cv::Mat buf(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data));
  const int flags = color == ImageColor::kGray    ? cv::IMREAD_GRAYSCALE
                    : color == ImageColor::kColor ? cv::IMREAD_COLOR
                                                  : cv::IMREAD_UNCHANGED;
  cv::Mat image = cv::imdecode(buf, flags);
  if (image.empty())
    Fail(ref, "cannot decode the CompressedImage (format '" + format + "', " +
                  std::to_string(size) + " bytes)");
  if (image.depth() != CV_8U)
    Fail(ref, "CompressedImage decodes to a non-8-bit image (format '" + format +
                  "'): 8-bit images only");
  return image;
}

}  // namespace mdevio::datasets
