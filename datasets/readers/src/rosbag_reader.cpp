#include "mdevio/datasets/rosbag_reader.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/ros_image.h"

namespace mdevio::datasets {
namespace {

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";
constexpr const char* kImuType = "sensor_msgs/Imu";

int64_t Ns(const ros::Time& t) {
  return static_cast<int64_t>(t.sec) * 1000000000LL + static_cast<int64_t>(t.nsec);
}

// Sorts the messages of one topic by stamp (stable, so equal stamps keep bag order); returns
// how many came after a later-stamped message; throws on a repeated stamp.
template <class Item>
size_t SortByStamp(std::vector<Item>* items, const std::string& path, const std::string& topic) {
  size_t late = 0;
  int64_t newest = INT64_MIN;
  for (const Item& it : *items) {
    if (it.t_ns < newest) ++late;
    newest = std::max(newest, it.t_ns);
  }
  std::stable_sort(items->begin(), items->end(),
                   [](const Item& a, const Item& b) { return a.t_ns < b.t_ns; });
  for (size_t k = 1; k < items->size(); ++k)
    if ((*items)[k].t_ns == (*items)[k - 1].t_ns)
      throw DatasetError(path, 0, "",
                         "topic '" + topic + "': messages " +
                             std::to_string((*items)[k - 1].index) + " and " +
                             std::to_string((*items)[k].index) + " have the same header.stamp " +
                             std::to_string((*items)[k].t_ns) + " ns");
  return late;
}

struct ImuItem {
  int64_t t_ns;
  size_t index;
  ImuRecord record;
};

struct ImageItem {
  int64_t t_ns;
  size_t index;    // place on the topic in bag order
  size_t message;  // into Impl::messages
};

}  // namespace

struct RosbagReader::Impl {
  std::string path;
  RosbagTopics topics;
  mutable rosbag::Bag bag;
  mutable std::mutex mutex;                       // rosbag::Bag reads are not thread-safe
  std::vector<rosbag::MessageInstance> messages;  // the image messages, bag order
  std::vector<ImageItem> images;                  // stamp order
  std::vector<int64_t> frame_t_ns;
  std::vector<ImuRecord> imu;
  bool compressed = false;
  std::string encoding;  // raw: the first image's; compressed: its format
  int width = 0, height = 0;
  size_t late_images = 0, late_imu = 0;

  // The message names the topic (the DatasetError field stays empty: it is not a file field).
  [[noreturn]] void Fail(const std::string& topic, const std::string& problem) const {
    const bool named = topic.empty() || problem.find("topic '" + topic + "'") != std::string::npos;
    throw DatasetError(path, 0, "", named ? problem : "topic '" + topic + "': " + problem);
  }
};

RosbagReader::RosbagReader(const std::string& path, const RosbagTopics& topics)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.topics = topics;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) m.Fail("", "bag file does not exist");
  try {
    m.bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    m.Fail("", std::string("cannot open as a ROS 1 bag: ") + e.what());
  }
  try {
    // The bag's topics and types, for the checks and the errors.
    rosbag::View all(m.bag);
    std::map<std::string, std::string> types;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) types[c->topic] = c->datatype;
    auto list = [&types] {
      std::string s;
      for (const auto& [topic, type] : types)
        s += (s.empty() ? "" : ", ") + topic + " (" + type + ")";
      return s.empty() ? std::string("none") : s;
    };
    auto require = [&](const std::string& topic, const std::string& key,
                       const std::vector<std::string>& allowed) {
      const auto it = types.find(topic);
      if (it == types.end()) {
        std::string hint;
        if (types.count(topic + "/compressed"))
          hint = "; '" + topic + "/compressed' exists: set " + key + " to it";
        m.Fail(topic,
               "the bag has no topic '" + topic + "' (" + key + "); its topics: " + list() + hint);
      }
      if (std::find(allowed.begin(), allowed.end(), it->second) == allowed.end()) {
        std::string a;
        for (const std::string& t : allowed) a += (a.empty() ? "" : " or ") + t;
        m.Fail(topic, "topic '" + topic + "' holds " + it->second + ", " + key + " needs " + a);
      }
      return it->second;
    };
    const std::string image_type =
        require(topics.image, "image_topic", {kImageType, kCompressedType});
    require(topics.imu, "imu_topic", {kImuType});
    m.compressed = image_type == kCompressedType;

    std::vector<ImuItem> imu;
    rosbag::View imu_view(m.bag, rosbag::TopicQuery(topics.imu));
    for (const rosbag::MessageInstance& mi : imu_view) {
      const auto msg = mi.instantiate<sensor_msgs::Imu>();
      if (!msg) m.Fail(topics.imu, "a message does not deserialize as sensor_msgs/Imu");
      ImuItem it{Ns(msg->header.stamp), imu.size(), {}};
      it.record.t_ns = it.t_ns;
      it.record.acc = {msg->linear_acceleration.x, msg->linear_acceleration.y,
                       msg->linear_acceleration.z};
      it.record.gyr = {msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z};
      if (!it.record.acc.allFinite() || !it.record.gyr.allFinite())
        m.Fail(topics.imu, DescribeRosMessage({path, topics.imu, it.index, it.t_ns}) +
                               ": linear_acceleration or angular_velocity is not finite");
      imu.push_back(std::move(it));
    }
    if (imu.empty()) m.Fail(topics.imu, "topic '" + topics.imu + "' has no messages");
    m.late_imu = SortByStamp(&imu, path, topics.imu);
    m.imu.reserve(imu.size());
    for (const ImuItem& it : imu) m.imu.push_back(it.record);

    rosbag::View image_view(m.bag, rosbag::TopicQuery(topics.image));
    for (const rosbag::MessageInstance& mi : image_view) {
      const size_t index = m.messages.size();
      int64_t t_ns = 0;
      if (m.compressed) {
        const auto msg = mi.instantiate<sensor_msgs::CompressedImage>();
        if (!msg) m.Fail(topics.image, "a message does not deserialize as " + image_type);
        t_ns = Ns(msg->header.stamp);
        if (index == 0) {
          m.encoding = msg->format;
          const cv::Mat first =
              DecodeRosCompressedImage(msg->format, msg->data.data(), msg->data.size(),
                                       ImageColor::kUnchanged, {path, topics.image, index, t_ns});
          m.width = first.cols;
          m.height = first.rows;
        }
      } else {
        const auto msg = mi.instantiate<sensor_msgs::Image>();
        if (!msg) m.Fail(topics.image, "a message does not deserialize as " + image_type);
        t_ns = Ns(msg->header.stamp);
        if (index == 0) {
          m.encoding = msg->encoding;
          m.width = static_cast<int>(msg->width);
          m.height = static_cast<int>(msg->height);
          // An unsupported encoding or a short buffer fails here, at open, not mid-run.
          RosRawImage raw{msg->encoding,     msg->width,       msg->height,     msg->step,
                          msg->is_bigendian, msg->data.data(), msg->data.size()};
          DecodeRosImage(raw, ImageColor::kUnchanged, {path, topics.image, index, t_ns});
        } else if (static_cast<int>(msg->width) != m.width ||
                   static_cast<int>(msg->height) != m.height) {
          m.Fail(topics.image, DescribeRosMessage({path, topics.image, index, t_ns}) + ": " +
                                   std::to_string(msg->width) + "x" + std::to_string(msg->height) +
                                   ", the first image is " + std::to_string(m.width) + "x" +
                                   std::to_string(m.height));
        }
      }
      m.messages.push_back(mi);
      m.images.push_back({t_ns, index, index});
    }
    if (m.images.empty()) m.Fail(topics.image, "topic '" + topics.image + "' has no messages");
    m.late_images = SortByStamp(&m.images, path, topics.image);
    for (const ImageItem& it : m.images) m.frame_t_ns.push_back(it.t_ns);
  } catch (const rosbag::BagException& e) {
    m.Fail("", std::string("cannot read the bag: ") + e.what());
  } catch (const ros::Exception& e) {
    m.Fail("", std::string("cannot read the bag: ") + e.what());
  }
}

RosbagReader::~RosbagReader() = default;

const std::string& RosbagReader::path() const { return impl_->path; }
const RosbagTopics& RosbagReader::topics() const { return impl_->topics; }
std::string RosbagReader::name() const {
  return std::filesystem::path(impl_->path).stem().string();
}
const std::vector<int64_t>& RosbagReader::frame_t_ns() const { return impl_->frame_t_ns; }
const std::vector<ImuRecord>& RosbagReader::imu_records() const { return impl_->imu; }
int RosbagReader::width() const { return impl_->width; }
int RosbagReader::height() const { return impl_->height; }
size_t RosbagReader::out_of_order_images() const { return impl_->late_images; }
size_t RosbagReader::out_of_order_imu() const { return impl_->late_imu; }

std::string RosbagReader::image_description() const {
  return std::string(impl_->compressed ? kCompressedType : kImageType) + " " + impl_->encoding;
}

cv::Mat RosbagReader::Image(size_t k, ImageColor color) const {
  const Impl& m = *impl_;
  if (k >= m.images.size())
    m.Fail(m.topics.image, "frame " + std::to_string(k) + " out of range (" +
                               std::to_string(m.images.size()) + " frames)");
  const ImageItem& it = m.images[k];
  const RosMessageRef ref{m.path, m.topics.image, it.index, it.t_ns};
  std::unique_lock<std::mutex> lock(m.mutex);
  cv::Mat image;
  try {
    if (m.compressed) {
      const auto msg = m.messages[it.message].instantiate<sensor_msgs::CompressedImage>();
      lock.unlock();
      image = DecodeRosCompressedImage(msg->format, msg->data.data(), msg->data.size(), color, ref);
    } else {
      const auto msg = m.messages[it.message].instantiate<sensor_msgs::Image>();
      lock.unlock();
      const RosRawImage raw{msg->encoding,     msg->width,       msg->height,     msg->step,
                            msg->is_bigendian, msg->data.data(), msg->data.size()};
      image = DecodeRosImage(raw, color, ref);
    }
  } catch (const rosbag::BagException& e) {
    m.Fail(m.topics.image, DescribeRosMessage(ref) + ": cannot read: " + e.what());
  }
  if (image.cols != m.width || image.rows != m.height)
    m.Fail(m.topics.image, DescribeRosMessage(ref) + ": " + std::to_string(image.cols) + "x" +
                               std::to_string(image.rows) + ", the first image is " +
                               std::to_string(m.width) + "x" + std::to_string(m.height));
  return image;
}

}  // namespace mdevio::datasets
