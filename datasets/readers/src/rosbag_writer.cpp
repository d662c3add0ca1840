#include "mdevio/datasets/rosbag_writer.h"

#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

ros::Time Stamp(int64_t t_ns) {
  if (t_ns < 0) throw std::invalid_argument("negative time " + std::to_string(t_ns) + " ns");
  ros::Time t;
  t.sec = static_cast<uint32_t>(t_ns / 1000000000LL);
  t.nsec = static_cast<uint32_t>(t_ns % 1000000000LL);
  return t;
}

}  // namespace

const char* RosImageFormatName(RosImageFormat f) {
  switch (f) {
    case RosImageFormat::kMono8:
      return "mono8";
    case RosImageFormat::kBgr8:
      return "bgr8";
    case RosImageFormat::kRgb8:
      return "rgb8";
    case RosImageFormat::kJpeg:
      return "jpeg";
    case RosImageFormat::kPng:
      return "png";
  }
  return "?";
}

RosImageFormat ParseRosImageFormat(const std::string& name) {
  for (RosImageFormat f : {RosImageFormat::kMono8, RosImageFormat::kBgr8, RosImageFormat::kRgb8,
                           RosImageFormat::kJpeg, RosImageFormat::kPng})
    if (name == RosImageFormatName(f)) return f;
  throw std::invalid_argument("image format must be mono8, bgr8, rgb8, jpeg or png (got '" + name +
                              "')");
}

struct RosbagWriter::Impl {
  std::string path;
  RosbagTopics topics;
  RosbagWriterOptions options;
  rosbag::Bag bag;
  uint32_t image_seq = 0, imu_seq = 0;
  bool open = false;
};

RosbagWriter::RosbagWriter(const std::string& path, const RosbagTopics& topics,
                           const RosbagWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->topics = topics;
  impl_->options = options;
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
    if (options.lz4) impl_->bag.setCompression(rosbag::compression::LZ4);
  } catch (const rosbag::BagException& e) {
    throw DatasetError(path, 0, "", std::string("cannot create the bag: ") + e.what());
  }
  impl_->open = true;
}

RosbagWriter::~RosbagWriter() {
  try {
    Close();
  } catch (...) {
  }
}

void RosbagWriter::Close() {
  if (!impl_->open) return;
  impl_->open = false;
  try {
    impl_->bag.close();
  } catch (const rosbag::BagException& e) {
    throw DatasetError(impl_->path, 0, "", std::string("cannot close the bag: ") + e.what());
  }
}

void RosbagWriter::AddImage(int64_t t_ns, const cv::Mat& image, int64_t record_t_ns) {
  Impl& m = *impl_;
  const std::string topic = "topic '" + m.topics.image + "': ";
  if (!m.open) throw DatasetError(m.path, 0, "", topic + "the bag is closed");
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw DatasetError(m.path, 0, "", topic + "AddImage needs an 8-bit 1- or 3-channel image");
  const ros::Time stamp = Stamp(t_ns), record = Stamp(record_t_ns < 0 ? t_ns : record_t_ns);
  std_msgs::Header header;
  header.seq = m.image_seq++;
  header.stamp = stamp;
  header.frame_id = m.options.image_frame_id;
  const RosImageFormat f = m.options.image_format;
  try {
    if (f == RosImageFormat::kJpeg || f == RosImageFormat::kPng) {
      sensor_msgs::CompressedImage msg;
      msg.header = header;
      std::vector<int> params;
      if (f == RosImageFormat::kJpeg) params = {cv::IMWRITE_JPEG_QUALITY, m.options.jpeg_quality};
      // image_transport's format string: "<encoding>; <codec> compressed <encoding>".
      const std::string enc = image.channels() == 1 ? "mono8" : "bgr8";
      msg.format = enc + "; " + RosImageFormatName(f) + " compressed " + enc;
      if (!cv::imencode(f == RosImageFormat::kJpeg ? ".jpg" : ".png", image, msg.data, params))
        throw DatasetError(m.path, 0, "", topic + "cannot encode the image");
      m.bag.write(m.topics.image, record, msg);
      return;
    }
    cv::Mat out;
    std::string encoding;
    if (f == RosImageFormat::kMono8) {
      encoding = "mono8";
      if (image.channels() == 3)
        cv::cvtColor(image, out, cv::COLOR_BGR2GRAY);
      else
        out = image;
    } else {
      encoding = f == RosImageFormat::kBgr8 ? "bgr8" : "rgb8";
      if (image.channels() == 1)
        cv::cvtColor(image, out,
                     f == RosImageFormat::kBgr8 ? cv::COLOR_GRAY2BGR : cv::COLOR_GRAY2RGB);
      else if (f == RosImageFormat::kRgb8)
        cv::cvtColor(image, out, cv::COLOR_BGR2RGB);
      else
        out = image;
    }
    if (!out.isContinuous()) out = out.clone();
    sensor_msgs::Image msg;
    msg.header = header;
    msg.height = static_cast<uint32_t>(out.rows);
    msg.width = static_cast<uint32_t>(out.cols);
    msg.encoding = encoding;
    msg.is_bigendian = 0;
    msg.step = static_cast<uint32_t>(out.cols * out.channels());
    msg.data.assign(out.data, out.data + static_cast<size_t>(msg.step) * out.rows);
    m.bag.write(m.topics.image, record, msg);
  } catch (const rosbag::BagException& e) {
    throw DatasetError(m.path, 0, "", topic + "cannot write: " + e.what());
  }
}

void RosbagWriter::AddImu(const ImuRecord& r, int64_t record_t_ns) {
  Impl& m = *impl_;
  const std::string topic = "topic '" + m.topics.imu + "': ";
  if (!m.open) throw DatasetError(m.path, 0, "", topic + "the bag is closed");
  sensor_msgs::Imu msg;
  msg.header.seq = m.imu_seq++;
  msg.header.stamp = Stamp(r.t_ns);
  msg.header.frame_id = m.options.imu_frame_id;
  msg.orientation_covariance[0] = -1;  // no orientation estimate (sensor_msgs/Imu convention)
  msg.linear_acceleration.x = r.acc.x();
  msg.linear_acceleration.y = r.acc.y();
  msg.linear_acceleration.z = r.acc.z();
  msg.angular_velocity.x = r.gyr.x();
  msg.angular_velocity.y = r.gyr.y();
  msg.angular_velocity.z = r.gyr.z();
  try {
    m.bag.write(m.topics.imu, Stamp(record_t_ns < 0 ? r.t_ns : record_t_ns), msg);
  } catch (const rosbag::BagException& e) {
    throw DatasetError(m.path, 0, "", topic + "cannot write: " + e.what());
  }
}

}  // namespace mdevio::datasets
