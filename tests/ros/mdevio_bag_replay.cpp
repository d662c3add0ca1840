// mdevio_bag_replay (test tool): plays a bag's image and IMU topics to a running ROS master, and
// records what the node publishes (odometry, path, /tf) into files, so that a test can compare
// the node with mdevio_vio on the same bag (node_loopback.sh).
//   mdevio_bag_replay --bag b.bag --image-topic /cam0/image_raw --imu-topic /imu0 --rate 0.5
//                     --odometry /vins_estimator/odometry --path /vins_estimator/path
//                     --out odom_tum.txt --summary summary.txt
// Playback starts once the node subscribes to both topics, paces by the bag's record time
// divided by --rate, and publishes every message in bag order; recording ends when no
// odometry came for --idle seconds after the last message was sent.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

namespace {

struct Recorded {
  std::mutex mutex;
  std::vector<nav_msgs::Odometry> odometry;
  size_t path_messages = 0, last_path_size = 0;
  int64_t last_path_stamp_ns = 0;
  size_t tf_world_body = 0, tf_body_camera = 0;
  double max_tf_odom_diff_m = 0;  // world->body translation vs the odometry of the same stamp
  std::map<int64_t, Eigen::Vector3d> tf_positions;
  std::chrono::steady_clock::time_point last_odometry = std::chrono::steady_clock::now();
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "mdevio_bag_replay", ros::init_options::AnonymousName);
  CLI::App app{"mdevio_bag_replay: plays a bag and records the node's odometry"};
  std::string bag_path, image_topic = "/cam0/image_raw", imu_topic = "/imu0";
  std::string odometry_topic = "/vins_estimator/odometry", path_topic = "/vins_estimator/path";
  std::string out_path, summary_path;
  double rate = 1.0, idle_s = 5.0, wait_s = 30.0;
  app.add_option("--bag", bag_path, "bag to play")->required();
  app.add_option("--image-topic", image_topic, "image topic");
  app.add_option("--imu-topic", imu_topic, "IMU topic");
  app.add_option("--rate", rate, "playback speed (1: the recording's)")->check(CLI::PositiveNumber);
  app.add_option("--odometry", odometry_topic, "odometry topic to record");
  app.add_option("--path", path_topic, "path topic to record");
  app.add_option("--out", out_path, "odometry as TUM (t x y z qx qy qz qw)")->required();
  app.add_option("--summary", summary_path, "counts (key value lines)");
  app.add_option("--idle", idle_s, "stop when no odometry came for this long after playback, s");
  app.add_option("--wait", wait_s, "wait this long for the node to subscribe, s");
  CLI11_PARSE(app, argc, argv);

  ros::NodeHandle nh;
  Recorded rec;
  ros::Subscriber sub_odom = nh.subscribe<nav_msgs::Odometry>(
      odometry_topic, 100000, [&rec](const nav_msgs::OdometryConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        rec.odometry.push_back(*m);
        rec.last_odometry = std::chrono::steady_clock::now();
      });
  ros::Subscriber sub_path = nh.subscribe<nav_msgs::Path>(
      path_topic, 100000, [&rec](const nav_msgs::PathConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        ++rec.path_messages;
        rec.last_path_size = m->poses.size();
        rec.last_path_stamp_ns = m->poses.empty() ? 0 : m->poses.back().header.stamp.toNSec();
      });
  ros::Subscriber sub_tf = nh.subscribe<tf2_msgs::TFMessage>(
      "/tf", 100000, [&rec](const tf2_msgs::TFMessageConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        for (const auto& t : m->transforms) {
          if (t.header.frame_id == "world" && t.child_frame_id == "body") {
            ++rec.tf_world_body;
            rec.tf_positions[t.header.stamp.toNSec()] = {
                t.transform.translation.x, t.transform.translation.y, t.transform.translation.z};
          }
          if (t.header.frame_id == "body" && t.child_frame_id == "camera") ++rec.tf_body_camera;
        }
      });
  ros::AsyncSpinner spinner(1);
  spinner.start();

  try {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{image_topic, imu_topic}));
    std::map<std::string, ros::Publisher> pubs;
    for (const rosbag::ConnectionInfo* c : view.getConnections()) {
      if (c->datatype == "sensor_msgs/Image")
        pubs[c->topic] = nh.advertise<sensor_msgs::Image>(c->topic, 100000);
      else if (c->datatype == "sensor_msgs/CompressedImage")
        pubs[c->topic] = nh.advertise<sensor_msgs::CompressedImage>(c->topic, 100000);
      else if (c->datatype == "sensor_msgs/Imu")
        pubs[c->topic] = nh.advertise<sensor_msgs::Imu>(c->topic, 100000);
      else
        throw std::runtime_error("topic " + c->topic + ": type " + c->datatype + " not played");
    }
    if (pubs.size() != 2) throw std::runtime_error(bag_path + ": needs both topics");
    // Wait for the node (and for our own subscriptions to connect to it).
    const auto t_wait = std::chrono::steady_clock::now();
    for (;;) {
      bool ready = sub_odom.getNumPublishers() > 0;
      for (auto& [topic, pub] : pubs) ready = ready && pub.getNumSubscribers() > 0;
      if (ready) break;
      if (std::chrono::steady_clock::now() - t_wait > std::chrono::duration<double>(wait_s))
        throw std::runtime_error("the node did not subscribe to both topics within --wait");
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let the links settle
    const auto wall0 = std::chrono::steady_clock::now();
    bool first = true;
    ros::Time bag0;
    size_t sent = 0;
    for (const rosbag::MessageInstance& mi : view) {
      if (!ros::ok()) break;
      if (first) bag0 = mi.getTime(), first = false;
      const double dt = (mi.getTime() - bag0).toSec() / rate;
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                std::chrono::duration<double>(dt)));
      ros::Publisher& pub = pubs.at(mi.getTopic());
      if (auto m = mi.instantiate<sensor_msgs::Imu>()) pub.publish(m);
      else if (auto i = mi.instantiate<sensor_msgs::Image>()) pub.publish(i);
      else if (auto c = mi.instantiate<sensor_msgs::CompressedImage>()) pub.publish(c);
      ++sent;
    }
    std::printf("mdevio_bag_replay: sent %zu messages in %.1f s\n", sent,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
    {
      std::lock_guard<std::mutex> lock(rec.mutex);
      rec.last_odometry = std::chrono::steady_clock::now();
    }
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      std::lock_guard<std::mutex> lock(rec.mutex);
      if (std::chrono::steady_clock::now() - rec.last_odometry >
          std::chrono::duration<double>(idle_s))
        break;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mdevio_bag_replay: error: %s\n", e.what());
    return 1;
  }
  spinner.stop();
  std::lock_guard<std::mutex> lock(rec.mutex);
  std::ofstream out(out_path);
  size_t tf_matched = 0;
  for (const nav_msgs::Odometry& o : rec.odometry) {
    const auto& p = o.pose.pose.position;
    const auto& q = o.pose.pose.orientation;
    char buf[256];
    std::snprintf(buf, sizeof(buf), "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                  o.header.stamp.toNSec() * 1e-9, p.x, p.y, p.z, q.x, q.y, q.z, q.w);
    out << buf;
    const auto it = rec.tf_positions.find(o.header.stamp.toNSec());
    if (it != rec.tf_positions.end()) {
      ++tf_matched;
      rec.max_tf_odom_diff_m =
          std::max(rec.max_tf_odom_diff_m, (it->second - Eigen::Vector3d(p.x, p.y, p.z)).norm());
    }
  }
  char summary[512];
  std::snprintf(summary, sizeof(summary),
                "odometry %zu\nodometry_frame %s\nodometry_child %s\npath_messages %zu\n"
                "last_path_size %zu\nlast_path_stamp_ns %lld\ntf_world_body %zu\n"
                "tf_body_camera %zu\ntf_matched %zu\nmax_tf_odom_diff_m %.3g\n",
                rec.odometry.size(),
                rec.odometry.empty() ? "-" : rec.odometry.front().header.frame_id.c_str(),
                rec.odometry.empty() ? "-" : rec.odometry.front().child_frame_id.c_str(),
                rec.path_messages, rec.last_path_size,
                static_cast<long long>(rec.last_path_stamp_ns), rec.tf_world_body,
                rec.tf_body_camera, tf_matched, rec.max_tf_odom_diff_m);
  std::printf("%s", summary);
  if (!summary_path.empty()) std::ofstream(summary_path) << summary;
  return 0;
}
