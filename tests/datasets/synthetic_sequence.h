// A small random EuRoC-style sequence written with EurocWriter, for round-trip and bad-input
// tests. Values are random doubles (not rounded), so an exact round trip is a real check of the
// number formatting.
#pragma once

#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mdevio/datasets/euroc_writer.h"

namespace mdevio::test {

struct SyntheticEuroc {
  datasets::Sequence seq;           // what was written (image/depth paths empty)
  std::vector<cv::Mat> images;      // CV_8UC1
  std::vector<cv::Mat> depths;      // CV_32FC1, metres
};

inline datasets::CameraCalibration SyntheticCamera() {
  datasets::CameraCalibration cam;
  cam.width = 64;
  cam.height = 48;
  cam.fx = 51.123456789012345;
  cam.fy = 50.987654321098765;
  cam.cx = 31.7;
  cam.cy = 23.9;
  cam.distortion_model = "radtan";
  cam.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  cam.rate_hz = 20;
  Eigen::Quaterniond q(0.5, -0.5, 0.5, -0.5);
  cam.T_b_c.linear() = q.toRotationMatrix();
  cam.T_b_c.translation() = Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949);
  return cam;
}

inline SyntheticEuroc WriteSyntheticEuroc(const std::string& root, int n_frames = 5,
                                          unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  SyntheticEuroc out;
  out.seq.camera = SyntheticCamera();
  out.seq.imu.acc_n = 2.0e-3;
  out.seq.imu.gyr_n = 1.6968e-04;
  out.seq.imu.acc_w = 3.0e-3;
  out.seq.imu.gyr_w = 1.9393e-05;
  out.seq.imu.rate_hz = 200;
  datasets::EurocWriter writer(root, out.seq.camera, out.seq.imu);
  const int64_t t0 = 1403715273262142976;
  for (int i = 0; i < n_frames; ++i) {
    const int64_t t = t0 + i * 50'000'000;
    cv::Mat img(48, 64, CV_8UC1);
    cv::randu(img, 0, 256);
    cv::Mat depth(48, 64, CV_32FC1);
    cv::randu(depth, 0.5, 20.0);
    writer.AddFrame(t, img);
    writer.AddDepth("depth0", t, depth, datasets::DepthWriteFormat::kNpyFloat32);
    out.images.push_back(img);
    out.depths.push_back(depth);
    datasets::FrameRecord f;
    f.t_ns = t;
    out.seq.frames.push_back(f);
  }
  for (int i = 0; i < 10 * n_frames; ++i) {
    datasets::ImuRecord r;
    r.t_ns = t0 + i * 5'000'000 + (i % 3);  // slightly non-uniform spacing
    r.acc = Eigen::Vector3d(u(rng), u(rng), u(rng));
    r.gyr = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.1;
    writer.AddImu(r);
    out.seq.imu_records.push_back(r);
  }
  for (int i = 0; i < 2 * n_frames; ++i) {
    datasets::GroundTruthRecord g;
    g.t_ns = t0 + i * 25'000'000;
    g.p_w_b = Eigen::Vector3d(u(rng), u(rng), u(rng));
    g.q_w_b = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    g.v_w = Eigen::Vector3d(u(rng), u(rng), u(rng));
    g.bg = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1e-3;
    g.ba = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1e-2;
    writer.AddGroundTruth(g);
    out.seq.ground_truth.push_back(g);
  }
  writer.Close();
  return out;
}

}  // namespace mdevio::test
