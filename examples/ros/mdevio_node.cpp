// mdevio_node: a ROS 1 node in place of VINS-Mono's vins_estimator (and its feature_tracker):
// subscribes to the yaml's image_topic (sensor_msgs/Image, or sensor_msgs/CompressedImage when
// the topic ends in /compressed) and imu_topic (sensor_msgs/Imu), runs the baseline VIO
// (vio_stream.h: the steps of mdevio_vio's offline loop), and publishes on VINS-Mono's names
// (docs/ros_node.md):
//   ~odometry     nav_msgs/Odometry  the IMU (body) frame in "world", velocity in "world"
//   ~path         nav_msgs/Path      every pose so far
//   ~camera_pose  nav_msgs/Odometry  the camera in "world"
//   /tf           world -> body, body -> camera
// With the default node name vins_estimator these are /vins_estimator/odometry etc.
//   mdevio_node _config_file:=euroc_config.yaml     (VINS-Mono's launch parameter)
// Every message is processed, in stamp order (none is dropped for being late): the result
// equals mdevio_vio --bag on the same data, at the cost of a lag when the machine is slower
// than the sensors.
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <string>
#include <thread>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

#include "mdevio/datasets/ros_image.h"
#include "vio_config.h"
#include "vio_stream.h"

namespace {

using mdevio::vio::VioStreamOutput;

int64_t Ns(const ros::Time& t) {
  return static_cast<int64_t>(t.sec) * 1000000000LL + static_cast<int64_t>(t.nsec);
}

ros::Time Stamp(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(t_ns));
  return t;
}

geometry_msgs::Pose PoseMsg(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  geometry_msgs::Pose m;
  m.position.x = p.x();
  m.position.y = p.y();
  m.position.z = p.z();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}

geometry_msgs::TransformStamped TransformMsg(const ros::Time& stamp, const std::string& parent,
                                             const std::string& child, const Eigen::Vector3d& p,
                                             const Eigen::Quaterniond& q) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = p.x();
  t.transform.translation.y = p.y();
  t.transform.translation.z = p.z();
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  return t;
}

// Messages as they arrive (callbacks: only queued) and the VIO in a thread of its own, so that
// a slow solve never makes roscpp drop a message from a full subscriber queue.
class Node {
 public:
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh, const mdevio::vio::VioConfig& config,
       const std::string& config_path)
      : stream_(config, config_path), name_(ros::this_node::getName()) {
    camera_width_ = config.camera->width;  // VioStream checked the calibration is given
    camera_height_ = config.camera->height;
    image_topic_ = config.image_topic.value_or("/cam0/image_raw");
    imu_topic_ = config.imu_topic.value_or("/imu0");
    const bool compressed = image_topic_.size() > 11 &&
                            image_topic_.compare(image_topic_.size() - 11, 11, "/compressed") == 0;
    pub_odometry_ = pnh.advertise<nav_msgs::Odometry>("odometry", 1000);
    pub_path_ = pnh.advertise<nav_msgs::Path>("path", 1000);
    pub_camera_ = pnh.advertise<nav_msgs::Odometry>("camera_pose", 1000);
    pub_tf_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 1000);
    // Large queues: the callbacks only append, the worker thread does the work.
    sub_imu_ =
        nh.subscribe(imu_topic_, 20000, &Node::OnImu, this, ros::TransportHints().tcpNoDelay());
    if (compressed)
      sub_image_ = nh.subscribe(image_topic_, 2000, &Node::OnCompressed, this);
    else
      sub_image_ = nh.subscribe(image_topic_, 2000, &Node::OnImage, this);
    path_.header.frame_id = "world";
    ROS_INFO(
        "%s: images on %s (%s), IMU on %s; publishing %s/odometry, %s/path, "
        "%s/camera_pose, /tf",
        name_.c_str(), image_topic_.c_str(),
        compressed ? "sensor_msgs/CompressedImage" : "sensor_msgs/Image", imu_topic_.c_str(),
        name_.c_str(), name_.c_str(), name_.c_str());
    worker_ = std::thread(&Node::Work, this);
  }

  ~Node() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    worker_.join();
    // printf: rosconsole is shut down by now.
    std::printf(
        "%s: %d frames to the estimator, %d poses published, %d frames before the first "
        "IMU sample, %zu waiting for IMU at shutdown; dropped (stamp not after the "
        "previous one, or not finite): %d images, %d IMU messages; %d images undecodable, %d "
        "of another size than the calibration's\n",
        name_.c_str(), stream_.frames_to_estimator(), published_,
        stream_.frames_skipped_before_imu(), stream_.waiting_frames(),
        dropped_images_ - stream_.frames_of_wrong_size(), dropped_imu_, bad_images_,
        stream_.frames_of_wrong_size());
    std::fflush(stdout);
  }

 private:
  struct Pending {
    sensor_msgs::ImuConstPtr imu;
    sensor_msgs::ImageConstPtr image;
    sensor_msgs::CompressedImageConstPtr compressed;
  };

  void Push(Pending p) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending_.push_back(std::move(p));
    }
    cv_.notify_one();
  }
  void OnImu(const sensor_msgs::ImuConstPtr& m) { Push({m, nullptr, nullptr}); }
  void OnImage(const sensor_msgs::ImageConstPtr& m) { Push({nullptr, m, nullptr}); }
  void OnCompressed(const sensor_msgs::CompressedImageConstPtr& m) { Push({nullptr, nullptr, m}); }

  void Work() {
    for (;;) {
      std::deque<Pending> batch;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || !pending_.empty(); });
        if (stop_) return;
        batch.swap(pending_);
      }
      for (const Pending& p : batch) Add(p);
      try {
        for (const VioStreamOutput& o : stream_.Process()) Publish(o);
      } catch (const std::exception& e) {
        ROS_FATAL("%s: %s", name_.c_str(), e.what());
        ros::shutdown();
        return;
      }
    }
  }

  void Add(const Pending& p) {
    if (p.imu) {
      const auto& m = *p.imu;
      mdevio::ImuSample s;
      s.t_ns = Ns(m.header.stamp);
      s.acc = {m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z};
      s.gyr = {m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z};
      if (!stream_.AddImu(s)) ++dropped_imu_;
      return;
    }
    const ros::Time stamp = p.image ? p.image->header.stamp : p.compressed->header.stamp;
    const mdevio::datasets::RosMessageRef ref{name_, image_topic_, image_index_++, Ns(stamp)};
    cv::Mat gray;
    try {
      if (p.image) {
        const auto& m = *p.image;
        const mdevio::datasets::RosRawImage raw{m.encoding,     m.width,       m.height,     m.step,
                                                m.is_bigendian, m.data.data(), m.data.size()};
        gray = mdevio::datasets::DecodeRosImage(raw, mdevio::datasets::ImageColor::kGray, ref);
      } else {
        const auto& m = *p.compressed;
        gray = mdevio::datasets::DecodeRosCompressedImage(m.format, m.data.data(), m.data.size(),
                                                          mdevio::datasets::ImageColor::kGray, ref);
      }
    } catch (const std::exception& e) {
      ++bad_images_;
      ROS_ERROR_THROTTLE(5.0, "%s", e.what());
      return;
    }
    if (!stream_.AddImage(ref.stamp_ns, gray)) {
      ++dropped_images_;
      if (stream_.frames_of_wrong_size() > wrong_size_warned_) {
        wrong_size_warned_ = stream_.frames_of_wrong_size();
        ROS_WARN_THROTTLE(5.0, "%s: image %dx%d dropped: the calibration is %dx%d (%d so far)",
                          name_.c_str(), gray.cols, gray.rows, camera_width_, camera_height_,
                          wrong_size_warned_);
      }
    }
  }

  void Publish(const VioStreamOutput& o) {
    if (o.failure)
      ROS_WARN("%s: failure (%s), re-initializing", name_.c_str(), o.failure_reason.c_str());
    if (o.imu_inconsistent)
      ROS_WARN("%s: IMU and vision disagree (IMU residual %.0fx this run's level; a step in a "
               "bias?)", name_.c_str(), o.imu_chi2_ratio);
    if (!o.initialized) return;
    const ros::Time stamp = Stamp(o.t_ns);
    const Eigen::Quaterniond q = o.state.q_w_b.normalized();
    nav_msgs::Odometry odom;
    odom.header.stamp = stamp;
    odom.header.frame_id = "world";
    odom.child_frame_id = "body";
    odom.pose.pose = PoseMsg(o.state.p_w_b, q);
    odom.twist.twist.linear.x = o.state.v_w.x();  // in "world", as VINS-Mono publishes it
    odom.twist.twist.linear.y = o.state.v_w.y();
    odom.twist.twist.linear.z = o.state.v_w.z();
    pub_odometry_.publish(odom);

    geometry_msgs::PoseStamped ps;
    ps.header = odom.header;
    ps.pose = odom.pose.pose;
    path_.header.stamp = stamp;
    path_.poses.push_back(ps);
    pub_path_.publish(path_);

    const Eigen::Vector3d p_c = o.state.p_w_b + q * o.T_i_c.translation();
    const Eigen::Quaterniond q_c = (q * Eigen::Quaterniond(o.T_i_c.rotation())).normalized();
    nav_msgs::Odometry cam;
    cam.header = odom.header;
    cam.child_frame_id = "camera";
    cam.pose.pose = PoseMsg(p_c, q_c);
    pub_camera_.publish(cam);

    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(TransformMsg(stamp, "world", "body", o.state.p_w_b, q));
    tf.transforms.push_back(TransformMsg(stamp, "body", "camera", o.T_i_c.translation(),
                                         Eigen::Quaterniond(o.T_i_c.rotation()).normalized()));
    pub_tf_.publish(tf);
    ++published_;
  }

  mdevio::vio::VioStream stream_;  // the worker thread's only
  std::string name_, image_topic_, imu_topic_;
  ros::Publisher pub_odometry_, pub_path_, pub_camera_, pub_tf_;
  ros::Subscriber sub_imu_, sub_image_;
  nav_msgs::Path path_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Pending> pending_;
  bool stop_ = false;
  std::thread worker_;
  size_t image_index_ = 0;
  int published_ = 0, dropped_images_ = 0, dropped_imu_ = 0, bad_images_ = 0;
  int wrong_size_warned_ = 0, camera_width_ = 0, camera_height_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "vins_estimator");
  ros::NodeHandle nh, pnh("~");
  std::string config_path;
  if (!pnh.getParam("config_file", config_path)) {
    std::fprintf(stderr,
                 "mdevio_node: error: set the parameter ~config_file to the yaml "
                 "(e.g. mdevio_node _config_file:=euroc_config.yaml, or <param "
                 "name=\"config_file\"> in a launch file, as for vins_estimator)\n");
    return 1;
  }
  try {
    const mdevio::vio::VioConfig config = mdevio::vio::LoadVioConfig(config_path);
    if (!config.ignored_keys.empty()) {
      std::string keys;
      for (const std::string& k : config.ignored_keys) keys += (keys.empty() ? "" : ", ") + k;
      ROS_WARN("%s: ignored (no effect in this program): %s", config_path.c_str(), keys.c_str());
    }
    Node node(nh, pnh, config, config_path);
    ros::spin();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mdevio_node: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
