// The ROS 1 bag reader (rosbag_reader.h) on bags the tests write themselves: the simulator's
// frames and IMU through RosbagWriter (mono8, bgr8, rgb8, png, jpeg), and bags written directly
// with rosbag::Bag (padded rows, stamps out of record order, bad inputs), so that the reader is
// not only checked against its own writer.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "datasets/temp_dir.h"
#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/rosbag_reader.h"
#include "mdevio/datasets/rosbag_writer.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::datasets {
namespace {

// 2 s of the simulator's textured room: frames and IMU as the VIO sees them.
struct SimData {
  std::vector<int64_t> t_ns;
  std::vector<cv::Mat> gray;   // CV_8UC1 as rendered
  std::vector<cv::Mat> color;  // CV_8UC3 BGR with distinct channels (so R/B order matters)
  std::vector<ImuRecord> imu;
};

const SimData& Sim() {
  static const SimData data = [] {
    sim::SuiteOptions so;
    so.duration_s = 2.0;
    const sim::SimulatedSequence s(sim::MakeSuiteScenario("rich_handheld", so));
    SimData d;
    for (size_t k = 0; k < s.num_frames(); ++k) {
      const sim::SimFrame f = s.RenderFrame(k);
      d.t_ns.push_back(f.t_ns);
      d.gray.push_back(f.image);
      cv::Mat inv = 255 - f.image, half = f.image / 2, bgr;
      cv::merge(std::vector<cv::Mat>{f.image, inv, half}, bgr);
      d.color.push_back(bgr);
    }
    d.imu = s.imu_records();
    return d;
  }();
  return data;
}

// Writes Sim() with IMU and images interleaved by time, as a recording holds them.
void WriteSim(const std::string& path, RosImageFormat format, bool color,
              const RosbagTopics& topics = {}, bool lz4 = false) {
  const SimData& d = Sim();
  RosbagWriterOptions o;
  o.image_format = format;
  o.lz4 = lz4;
  RosbagWriter w(path, topics, o);
  size_t i = 0;
  for (size_t k = 0; k < d.t_ns.size(); ++k) {
    while (i < d.imu.size() && d.imu[i].t_ns <= d.t_ns[k]) w.AddImu(d.imu[i++]);
    w.AddImage(d.t_ns[k], color ? d.color[k] : d.gray[k]);
  }
  while (i < d.imu.size()) w.AddImu(d.imu[i++]);
  w.Close();
}

double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  double m = 0;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::minMaxLoc(diff.reshape(1), nullptr, &m);
  return m;
}

void ExpectStreamsMatch(const RosbagReader& r) {
  const SimData& d = Sim();
  ASSERT_EQ(r.frame_t_ns(), d.t_ns);
  ASSERT_EQ(r.imu_records().size(), d.imu.size());
  for (size_t k = 0; k < d.imu.size(); ++k) {
    ASSERT_EQ(r.imu_records()[k].t_ns, d.imu[k].t_ns) << k;
    ASSERT_EQ(r.imu_records()[k].acc, d.imu[k].acc) << k;  // float64 in the message: exact
    ASSERT_EQ(r.imu_records()[k].gyr, d.imu[k].gyr) << k;
  }
  EXPECT_EQ(r.width(), d.gray[0].cols);
  EXPECT_EQ(r.height(), d.gray[0].rows);
  EXPECT_EQ(r.out_of_order_images(), 0u);
  EXPECT_EQ(r.out_of_order_imu(), 0u);
}

TEST(RosbagReader, Mono8RoundTripOfTheSimulator) {
  test::TempDir dir;
  const std::string bag = dir.str() + "/sim_mono8.bag";
  WriteSim(bag, RosImageFormat::kMono8, false);
  const RosbagReader r(bag, {});
  EXPECT_EQ(r.name(), "sim_mono8");
  EXPECT_EQ(r.image_description(), "sensor_msgs/Image mono8");
  ExpectStreamsMatch(r);
  const SimData& d = Sim();
  ASSERT_GE(d.t_ns.size(), 30u);  // 2 s at 20 Hz
  for (size_t k = 0; k < d.t_ns.size(); ++k) {
    const cv::Mat g = r.Image(k);
    ASSERT_EQ(g.type(), CV_8UC1);
    ASSERT_EQ(MaxAbsDiff(g, d.gray[k]), 0) << k;
  }
  // Colour on request: the grey value in every channel.
  cv::Mat c = r.Image(3, ImageColor::kColor), expected;
  cv::cvtColor(d.gray[3], expected, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(MaxAbsDiff(c, expected), 0);
  EXPECT_THROW(r.Image(d.t_ns.size()), DatasetError);
}

TEST(RosbagReader, Bgr8AndRgb8GiveTheSameBgrPixels) {
  test::TempDir dir;
  const SimData& d = Sim();
  for (RosImageFormat f : {RosImageFormat::kBgr8, RosImageFormat::kRgb8}) {
    SCOPED_TRACE(RosImageFormatName(f));
    const std::string bag = dir.str() + "/sim_" + RosImageFormatName(f) + ".bag";
    WriteSim(bag, f, true);
    const RosbagReader r(bag, {});
    EXPECT_EQ(r.image_description(), std::string("sensor_msgs/Image ") + RosImageFormatName(f));
    ExpectStreamsMatch(r);
    for (size_t k : {size_t{0}, d.t_ns.size() / 2, d.t_ns.size() - 1}) {
      EXPECT_EQ(MaxAbsDiff(r.Image(k, ImageColor::kColor), d.color[k]), 0) << k;
      cv::Mat gray;
      cv::cvtColor(d.color[k], gray, cv::COLOR_BGR2GRAY);
      EXPECT_EQ(MaxAbsDiff(r.Image(k), gray), 0) << k;  // the VIO's grey conversion
    }
    // The channels really differ, so a swapped R/B would have shown.
    EXPECT_GT(MaxAbsDiff(d.color[0], d.color[0].clone().setTo(0)), 0);
    cv::Mat swapped;
    cv::cvtColor(d.color[0], swapped, cv::COLOR_BGR2RGB);
    EXPECT_GT(MaxAbsDiff(swapped, d.color[0]), 50);
  }
}

TEST(RosbagReader, CompressedPngIsLosslessAndJpegClose) {
  test::TempDir dir;
  const SimData& d = Sim();
  const std::string png = dir.str() + "/sim_png.bag", jpg = dir.str() + "/sim_jpeg.bag";
  // The compressed topic's name as image_transport publishes it; lz4 chunks for once.
  RosbagTopics topics;
  topics.image = "/cam0/image_raw/compressed";
  WriteSim(png, RosImageFormat::kPng, false, topics, true);
  WriteSim(jpg, RosImageFormat::kJpeg, true, topics);
  const RosbagReader rp(png, topics), rj(jpg, topics);
  EXPECT_EQ(rp.image_description(), "sensor_msgs/CompressedImage mono8; png compressed mono8");
  EXPECT_EQ(rj.image_description(), "sensor_msgs/CompressedImage bgr8; jpeg compressed bgr8");
  ExpectStreamsMatch(rp);
  ExpectStreamsMatch(rj);
  for (size_t k = 0; k < d.t_ns.size(); k += 7) {
    EXPECT_EQ(MaxAbsDiff(rp.Image(k), d.gray[k]), 0) << k;
    // jpeg: luminance close (PSNR), colour channels in the right order (a swap of R and B
    // would be off by ~100 on average; 4:2:0 chroma subsampling of the texture costs ~6).
    const cv::Mat c = rj.Image(k, ImageColor::kColor);
    ASSERT_EQ(c.type(), CV_8UC3);
    cv::Mat diff, gray;
    cv::absdiff(c, d.color[k], diff);
    const cv::Scalar mean_diff = cv::mean(diff);
    for (int ch = 0; ch < 3; ++ch) EXPECT_LT(mean_diff[ch], 12.0) << k << " channel " << ch;
    cv::cvtColor(d.color[k], gray, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::PSNR(rj.Image(k), gray), 40.0) << k;  // measured 48 dB
  }
}

// Written with rosbag::Bag directly: rows padded (step > width), the bag's record time in
// arrival order but the header stamps of two images and one IMU message swapped.
TEST(RosbagReader, PaddedRowsAndOutOfOrderStampsByHand) {
  test::TempDir dir;
  const std::string path = dir.str() + "/hand.bag";
  const int w = 7, h = 5, step = 12;
  const std::vector<int64_t> stamps = {1000000000, 1100000000, 1300000000, 1200000000, 1400000000};
  {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    for (size_t k = 0; k < stamps.size(); ++k) {
      sensor_msgs::Image m;
      m.header.stamp.fromNSec(stamps[k]);
      m.width = w;
      m.height = h;
      m.step = step;
      m.encoding = "mono8";
      m.data.assign(static_cast<size_t>(step) * h, 255);  // padding bytes 255
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) m.data[y * step + x] = static_cast<uint8_t>(10 * k + x + 2 * y);
      bag.write("/cam0/image_raw", ros::Time(1.0 + 0.1 * k), m);
    }
    for (int k = 0; k < 60; ++k) {
      sensor_msgs::Imu m;
      const int j = k == 10 ? 11 : k == 11 ? 10 : k;  // one swap
      m.header.stamp.fromNSec(900000000 + 10000000LL * j);
      m.linear_acceleration.z = 9.81 + j;
      m.angular_velocity.x = 0.01 * j;
      bag.write("/imu0", ros::Time(0.9 + 0.01 * k), m);
    }
  }
  const RosbagReader r(path, {});
  const std::vector<int64_t> sorted = {1000000000, 1100000000, 1200000000, 1300000000, 1400000000};
  EXPECT_EQ(r.frame_t_ns(), sorted);
  EXPECT_EQ(r.out_of_order_images(), 1u);
  EXPECT_EQ(r.out_of_order_imu(), 1u);
  ASSERT_EQ(r.imu_records().size(), 60u);
  for (size_t k = 0; k < 60; ++k) {
    EXPECT_EQ(r.imu_records()[k].t_ns, 900000000 + 10000000LL * static_cast<int64_t>(k));
    EXPECT_EQ(r.imu_records()[k].acc.z(), 9.81 + k);  // the values moved with their stamps
    EXPECT_EQ(r.imu_records()[k].gyr.x(), 0.01 * k);
  }
  EXPECT_EQ(r.width(), w);
  EXPECT_EQ(r.height(), h);
  // Frame 2 (stamp 1.2 s) is the 4th message written (k = 3); no padding byte got in.
  const cv::Mat f2 = r.Image(2);
  ASSERT_EQ(f2.size(), cv::Size(w, h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_EQ(f2.at<uint8_t>(y, x), 30 + x + 2 * y) << x << "," << y;
}

// Runs `f`, expects a DatasetError whose message holds every one of `parts`.
template <class F>
void ExpectError(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const DatasetError& e) {
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
          << "'" << p << "' not in: " << e.what();
  }
}

TEST(RosbagReader, MissingTopicListsTheBagsTopics) {
  test::TempDir dir;
  const std::string path = dir.str() + "/imu_only.bag";
  {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    sensor_msgs::Imu m;
    m.header.stamp.fromNSec(1000);
    bag.write("/imu0", ros::Time(1.0), m);
    sensor_msgs::CompressedImage c;
    c.header.stamp.fromNSec(1000);
    c.format = "jpeg";
    bag.write("/cam0/image_raw/compressed", ros::Time(1.0), c);
  }
  ExpectError([&] { RosbagReader r(path, {}); },
              {path, "no topic '/cam0/image_raw' (image_topic)",
               "/imu0 (sensor_msgs/Imu)",
               "/cam0/image_raw/compressed (sensor_msgs/CompressedImage)",
               "'/cam0/image_raw/compressed' exists: set image_topic to it"});
  RosbagTopics t;
  t.image = "/cam0/image_raw/compressed";
  t.imu = "/mavros/imu/data";
  ExpectError([&] { RosbagReader r(path, t); }, {path, "no topic '/mavros/imu/data' (imu_topic)"});
  // A topic of another type.
  t.imu = "/cam0/image_raw/compressed";
  ExpectError([&] { RosbagReader r(path, t); },
              {"holds sensor_msgs/CompressedImage, imu_topic needs sensor_msgs/Imu"});
  // An empty CompressedImage cannot be decoded: named at open.
  t.imu = "/imu0";
  ExpectError([&] { RosbagReader r(path, t); },
              {path, "topic '/cam0/image_raw/compressed' message 0", "no data"});
}

TEST(RosbagReader, UnsupportedEncodingDuplicateStampsAndBadFiles) {
  test::TempDir dir;
  auto write = [&](const std::string& name, const std::string& encoding, int64_t second_stamp) {
    const std::string path = dir.str() + "/" + name;
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    for (int64_t s : {int64_t{1000000000}, second_stamp}) {
      sensor_msgs::Image m;
      m.header.stamp.fromNSec(s);
      m.width = 4;
      m.height = 2;
      m.encoding = encoding;
      m.step = encoding == "mono16" ? 8 : 4;
      m.data.assign(m.step * 2, 7);
      bag.write("/cam0/image_raw", ros::Time(1.0), m);
      sensor_msgs::Imu i;
      i.header.stamp.fromNSec(s);
      bag.write("/imu0", ros::Time(1.0), i);
    }
    return path;
  };
  const std::string mono16 = write("mono16.bag", "mono16", 2000000000);
  ExpectError([&] { RosbagReader r(mono16, {}); },
              {mono16, "topic '/cam0/image_raw' message 0", "encoding 'mono16' is not supported"});
  const std::string bayer = write("bayer.bag", "bayer_rggb8", 2000000000);
  ExpectError([&] { RosbagReader r(bayer, {}); }, {"encoding 'bayer_rggb8' is not supported"});
  const std::string dup = write("dup.bag", "mono8", 1000000000);
  ExpectError([&] { RosbagReader r(dup, {}); },
              {dup, "messages 0 and 1 have the same header.stamp 1000000000 ns"});
  ExpectError([&] { RosbagReader r(dir.str() + "/absent.bag", {}); },
              {dir.str() + "/absent.bag", "does not exist"});
  const std::string text = dir.str() + "/not_a_bag.bag";
  std::ofstream(text) << "this is not a bag\n";
  ExpectError([&] { RosbagReader r(text, {}); }, {text, "cannot open as a ROS 1 bag"});
}

}  // namespace
}  // namespace mdevio::datasets
