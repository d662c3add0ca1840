// mdevio_euroc_to_bag: a EuRoC ASL folder (a real one, or what mdevio_simulate writes) as a
// ROS 1 bag in the layout of EuRoC's published bags: sensor_msgs/Image on /cam0/image_raw and
// sensor_msgs/Imu on /imu0 (docs/datasets.md, "ROS bags").
//   mdevio_euroc_to_bag --euroc /data/sim/rich_handheld --bag rich_handheld.bag
//                       [--format mono8|bgr8|rgb8|jpeg|png] [--lz4]
//                       [--config-in config/sim_default.yaml --config-out bag.yaml]
// --config-out writes --config-in followed by the folder's calibration in VINS-Mono's keys
// (camera, extrinsicRotation/extrinsicTranslation, the Kalibr noise densities, the topics): a
// bag carries no calibration, so `mdevio_vio --bag` needs it in the configuration.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/rosbag_writer.h"

namespace {

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// The calibration keys of a sequence (IMU frame = the estimator's body, as in VINS-Mono).
std::string CalibrationYaml(const mdevio::datasets::Sequence& s,
                            const mdevio::datasets::RosbagTopics& topics) {
  const auto& c = s.camera;
  const Eigen::Isometry3d T_i_c = s.imu.T_b_i.inverse() * c.T_b_c;
  std::ostringstream os;
  os << "\n# Written by mdevio_euroc_to_bag from " << s.root << "\n";
  os << "image_topic: \"" << topics.image << "\"\nimu_topic: \"" << topics.imu << "\"\n";
  const bool equidistant = c.distortion_model == "equidistant" && c.distortion.size() == 4;
  if (c.distortion_model != "none" && !c.distortion.empty() && !equidistant &&
      !(c.distortion_model == "radtan" && c.distortion.size() == 4))
    throw std::runtime_error(s.root + ": camera distortion '" + c.distortion_model + "' with " +
                             std::to_string(c.distortion.size()) +
                             " coefficients has no VINS-Mono form");
  os << "model_type: " << (equidistant ? "KANNALA_BRANDT" : "PINHOLE") << "\n";
  os << "image_width: " << c.width << "\nimage_height: " << c.height << "\n";
  if (equidistant) {
    os << "projection_parameters:\n   k2: " << Num(c.distortion[0])
       << "\n   k3: " << Num(c.distortion[1]) << "\n   k4: " << Num(c.distortion[2])
       << "\n   k5: " << Num(c.distortion[3]) << "\n   mu: " << Num(c.fx)
       << "\n   mv: " << Num(c.fy) << "\n   u0: " << Num(c.cx) << "\n   v0: " << Num(c.cy) << "\n";
  } else {
    const bool has = !c.distortion.empty() && c.distortion_model != "none";
    os << "distortion_parameters:\n   k1: " << Num(has ? c.distortion[0] : 0)
       << "\n   k2: " << Num(has ? c.distortion[1] : 0)
       << "\n   p1: " << Num(has ? c.distortion[2] : 0)
       << "\n   p2: " << Num(has ? c.distortion[3] : 0) << "\n";
    os << "projection_parameters:\n   fx: " << Num(c.fx) << "\n   fy: " << Num(c.fy)
       << "\n   cx: " << Num(c.cx) << "\n   cy: " << Num(c.cy) << "\n";
  }
  const Eigen::Matrix3d R = T_i_c.rotation();
  const Eigen::Vector3d p = T_i_c.translation();
  os << "extrinsicRotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [";
  for (int i = 0; i < 9; ++i) os << (i ? ", " : "") << Num(R(i / 3, i % 3));
  os << "]\nextrinsicTranslation: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: ["
     << Num(p.x()) << ", " << Num(p.y()) << ", " << Num(p.z()) << "]\n";
  os << "accelerometer_noise_density: " << Num(s.imu.acc_n) << "\n";
  os << "gyroscope_noise_density: " << Num(s.imu.gyr_n) << "\n";
  os << "accelerometer_random_walk: " << Num(s.imu.acc_w) << "\n";
  os << "gyroscope_random_walk: " << Num(s.imu.gyr_w) << "\n";
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mdevio_euroc_to_bag: a EuRoC ASL folder as a ROS 1 bag (EuRoC's bag layout)"};
  std::string euroc, bag, format = "mono8", config_in, config_out;
  mdevio::datasets::RosbagTopics topics;
  bool lz4 = false;
  int jpeg_quality = 95;
  app.add_option("--euroc", euroc, "EuRoC sequence root (folder holding mav0/)")->required();
  app.add_option("--bag", bag, "bag to write")->required();
  app.add_option("--format", format,
                 "images: mono8, bgr8, rgb8 (sensor_msgs/Image), jpeg, png "
                 "(sensor_msgs/CompressedImage)");
  app.add_option("--jpeg-quality", jpeg_quality, "jpeg quality 1..100")->check(CLI::Range(1, 100));
  app.add_option("--image-topic", topics.image, "image topic");
  app.add_option("--imu-topic", topics.imu, "IMU topic");
  app.add_flag("--lz4", lz4, "lz4 chunk compression");
  app.add_option("--config-in", config_in, "configuration to copy into --config-out");
  app.add_option("--config-out", config_out,
                 "write --config-in plus the folder's calibration and the topics (VINS-Mono keys)");
  CLI11_PARSE(app, argc, argv);
  try {
    const mdevio::datasets::Sequence seq = mdevio::datasets::ReadEuroc(euroc);
    mdevio::datasets::RosbagWriterOptions wo;
    wo.image_format = mdevio::datasets::ParseRosImageFormat(format);
    wo.jpeg_quality = jpeg_quality;
    wo.lz4 = lz4;
    if (!config_out.empty()) {
      std::string base;
      if (!config_in.empty()) {
        std::ifstream in(config_in);
        if (!in) throw std::runtime_error("cannot read --config-in " + config_in);
        std::stringstream ss;
        ss << in.rdbuf();
        base = ss.str();
      }
      std::ofstream out(config_out);
      if (!out) throw std::runtime_error("cannot write --config-out " + config_out);
      out << base << CalibrationYaml(seq, topics);
      if (!out) throw std::runtime_error("cannot write --config-out " + config_out);
    }
    mdevio::datasets::RosbagWriter writer(bag, topics, wo);
    // Interleaved in time, as a recording holds them.
    size_t i = 0;
    for (size_t k = 0; k < seq.frames.size(); ++k) {
      while (i < seq.imu_records.size() && seq.imu_records[i].t_ns <= seq.frames[k].t_ns)
        writer.AddImu(seq.imu_records[i++]);
      writer.AddImage(seq.frames[k].t_ns, mdevio::datasets::LoadFrameImage(
                                              seq, k, mdevio::datasets::ImageColor::kUnchanged));
    }
    while (i < seq.imu_records.size()) writer.AddImu(seq.imu_records[i++]);
    writer.Close();
    std::printf("wrote %s: %zu images (%s) on %s, %zu IMU messages on %s\n", bag.c_str(),
                seq.frames.size(), format.c_str(), topics.image.c_str(), seq.imu_records.size(),
                topics.imu.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mdevio_euroc_to_bag: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
