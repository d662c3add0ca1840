// TartanAir v1 and TartanGround readers. On the real fragment in ../shared/data: layout,
// intrinsics, times, and the NED -> camera-optical change of frame, checked photometrically:
// warping frame A into frame B with the true depth and the converted poses must match the
// image, and must match much better than with the unconverted (NED body) poses. TartanGround
// and bad input on fixtures written by the test.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/npy.h"
#include "mdevio/datasets/tartanair_reader.h"

namespace fs = std::filesystem;
namespace ds = mdevio::datasets;
using mdevio::test::CaptureError;

namespace {

const std::string kFragment = std::string(MDEVIO_SHARED_DATA) + "/tartanair_fragment";

Eigen::Isometry3d Pose(const ds::GroundTruthRecord& g) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = g.q_w_b.toRotationMatrix();
  T.translation() = g.p_w_b;
  return T;
}

// Depth consistency of two views: A's pixels are lifted with A's depth map, moved into camera B
// with the two poses, and their predicted depth is compared with B's depth map where they land.
// Returns the median relative depth error; `landed` = number of samples that landed on valid
// depth in B. Texture plays no part (TartanAir's hospital walls are mostly uniform white).
double DepthConsistency(const cv::Mat& depth_a, const Eigen::Isometry3d& T_w_a,
                        const cv::Mat& depth_b, const Eigen::Isometry3d& T_w_b,
                        const ds::CameraCalibration& K, int* landed, bool as_range = false) {
  const Eigen::Isometry3d T_b_a = T_w_b.inverse() * T_w_a;
  std::vector<double> err;
  for (int v = 2; v < depth_a.rows - 2; v += 4) {
    for (int u = 2; u < depth_a.cols - 2; u += 4) {
      const float z = depth_a.at<float>(v, u);
      if (!(z > 0.1f && z < 100.f)) continue;  // sky and invalid depth
      // TartanAir depth is z along the optical axis: the ray has z = 1 (as_range tests the
      // other reading, distance along a unit ray).
      Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      if (as_range) ray.normalize();
      const Eigen::Vector3d p_b = T_b_a * (z * ray);
      if (p_b.z() < 0.1) continue;
      const int ub = static_cast<int>(std::lround(K.fx * p_b.x() / p_b.z() + K.cx));
      const int vb = static_cast<int>(std::lround(K.fy * p_b.y() / p_b.z() + K.cy));
      if (ub < 0 || vb < 0 || ub >= depth_b.cols || vb >= depth_b.rows) continue;
      const float zb = depth_b.at<float>(vb, ub);
      if (!(zb > 0.1f && zb < 100.f)) continue;
      err.push_back(std::abs(p_b.z() - zb) / zb);
    }
  }
  *landed = static_cast<int>(err.size());
  if (err.empty()) return 1e9;
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  return err[err.size() / 2];
}

TEST(TartanAirReader, ReadsTheRealFragment) {
  if (!fs::is_directory(kFragment))
    GTEST_SKIP() << "reference data absent: " << kFragment << " (see ../shared/data/README.md)";
  const ds::Sequence seq = ds::ReadTartanAir(kFragment);
  EXPECT_EQ(seq.camera.width, 640);
  EXPECT_EQ(seq.camera.height, 480);
  EXPECT_EQ(seq.camera.fx, 320);
  EXPECT_EQ(seq.camera.cy, 240);
  const int n_poses = mdevio::test::CountDataLines(kFragment + "/pose_left.txt");
  EXPECT_EQ(n_poses, 189);
  EXPECT_EQ(static_cast<int>(seq.ground_truth.size()), n_poses);
  ASSERT_EQ(seq.frames.size(), 4u);  // the fragment holds frames 0, 50, 100, 188
  const int64_t expected_t[] = {0, 5'000'000'000, 10'000'000'000, 18'800'000'000};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(seq.frames[i].t_ns, expected_t[i]);
    EXPECT_FALSE(seq.frames[i].depth_path.empty());
  }
  EXPECT_EQ(seq.ground_truth[188].t_ns, 18'800'000'000);
  EXPECT_TRUE(seq.imu_records.empty());

  // First pose line: t_NED = (-12.84, 13.279, -8.343) -> z-up world (x, -y, -z).
  const auto& g0 = seq.ground_truth[0];
  EXPECT_NEAR(g0.p_w_b.x(), -1.284026908874511719e+01, 1e-12);
  EXPECT_NEAR(g0.p_w_b.y(), -1.327905941009521484e+01, 1e-12);
  EXPECT_NEAR(g0.p_w_b.z(), 8.343176841735839844e+00, 1e-12);
  // The drone camera looks roughly level: its optical y axis (down) points down in a z-up world.
  for (const auto& g : seq.ground_truth)
    EXPECT_LT((g.q_w_b * Eigen::Vector3d::UnitY()).z(), -0.5) << g.t_ns;

  const cv::Mat depth = ds::LoadFrameDepth(seq, 0, ds::DepthSourceConfig{});
  EXPECT_EQ(depth.type(), CV_32FC1);
  EXPECT_EQ(depth.cols, 640);
  double lo = 0, hi = 0;
  cv::minMaxLoc(depth, &lo, &hi);
  EXPECT_GT(lo, 0.0);
}

TEST(TartanAirReader, NedToOpticalConversionMakesTheTrueDepthsAgree) {
  if (!fs::is_directory(kFragment))
    GTEST_SKIP() << "reference data absent: " << kFragment;
  const ds::Sequence seq = ds::ReadTartanAir(kFragment);
  ds::TartanAirReaderOptions ned;
  ned.world = ds::WorldFrame::kNed;
  const ds::Sequence seq_ned = ds::ReadTartanAir(kFragment, ned);
  const auto rows = mdevio::test::ReadLines(kFragment + "/pose_left.txt");
  // The raw file pose (optionally read as world-in-camera) times a body-to-camera rotation.
  const auto raw_pose = [&](int index, const Eigen::Matrix3d& R_n_c, bool inverted) {
    std::istringstream in(rows[index]);
    double v[7];
    for (double& x : v) in >> x;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    if (inverted) T = T.inverse();
    Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
    C.linear() = R_n_c;
    return T * C;
  };
  // All 24 signed axis permutations with determinant +1: the conversion and its 23 rivals.
  std::vector<Eigen::Matrix3d> rotations;
  const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perm) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int c = 0; c < 3; ++c) R(p[c], c) = ((signs >> c) & 1) ? -1 : 1;
      if (R.determinant() > 0) rotations.push_back(R);
    }
  }
  ASSERT_EQ(rotations.size(), 24u);
  Eigen::Matrix3d R_n_c;
  R_n_c << 0, 0, 1, 1, 0, 0, 0, 1, 0;

  // Frames 0 and 50 share part of their view (50->100 and 100->188 barely do).
  for (const auto& [ka, kb] : {std::pair<int, int>{0, 1}, std::pair<int, int>{1, 0}}) {
    const int ia = ka == 0 ? 0 : 50, ib = kb == 0 ? 0 : 50;
    const cv::Mat da = ds::LoadFrameDepth(seq, ka, ds::DepthSourceConfig{});
    const cv::Mat db = ds::LoadFrameDepth(seq, kb, ds::DepthSourceConfig{});
    int n_ok = 0, n_ned = 0;
    const double e_ok = DepthConsistency(da, Pose(seq.ground_truth[ia]), db,
                                         Pose(seq.ground_truth[ib]), seq.camera, &n_ok);
    const double e_ned = DepthConsistency(da, Pose(seq_ned.ground_truth[ia]), db,
                                          Pose(seq_ned.ground_truth[ib]), seq.camera, &n_ned);
    std::printf("frames %d->%d: converted poses: median relative depth error %.4f over %d "
                "samples\n", ia, ib, e_ok, n_ok);
    // Measured: 0.0039 (0->50, 4439 samples) and 0.0025 (50->0, 293 samples). 1% holds both with
    // margin; interpolation-free nearest-pixel lookup at depth edges is what keeps it above 0.
    EXPECT_LT(e_ok, 0.01);
    EXPECT_GE(n_ok, 200);  // enough samples for a median
    // The world choice is one rigid change for both cameras: the same result.
    EXPECT_NEAR(e_ned, e_ok, 1e-9);
    EXPECT_EQ(n_ned, n_ok);
    // Every other reading of the file is far worse (the best rival measured 0.054) or sees
    // nothing in common.
    double best_rival = 1e9;
    for (const Eigen::Matrix3d& R : rotations) {
      for (bool inverted : {false, true}) {
        int n = 0;
        const double e = DepthConsistency(da, raw_pose(ia, R, inverted), db,
                                          raw_pose(ib, R, inverted), seq.camera, &n);
        if (!inverted && R.isApprox(R_n_c)) {
          EXPECT_NEAR(e, e_ok, 1e-9) << "reader and test disagree on the conversion";
          continue;
        }
        if (n >= 200) best_rival = std::min(best_rival, e);
      }
    }
    std::printf("  best of the 47 wrong conventions: %.4f\n", best_rival);
    EXPECT_GT(best_rival, 4 * e_ok);
    EXPECT_GT(best_rival, 0.03);
    // And the depth is z-depth, not range along the ray (measured 0.25 and 0.115 as range).
    int n_range = 0;
    const double e_range = DepthConsistency(da, Pose(seq.ground_truth[ia]), db,
                                            Pose(seq.ground_truth[ib]), seq.camera, &n_range, true);
    std::printf("  depth read as range: %.4f\n", e_range);
    EXPECT_GT(e_range, 4 * e_ok);
  }
}

// ---- Fixtures written by the tests: TartanGround layout and malformed input. ----

void WriteF64Npy(const fs::path& p, const std::vector<std::size_t>& shape,
                 const std::vector<double>& v) {
  ds::NpyArray a;
  a.dtype = ds::NpyDtype::kFloat64;
  a.shape = shape;
  a.data.resize(v.size() * 8);
  std::memcpy(a.data.data(), v.data(), a.data.size());
  ds::WriteNpy(p.string(), a);
}

struct GroundFixture {
  std::vector<cv::Mat> depth;
  std::vector<double> imu_t, acc, gyr, cam_t;
};

// Env/Data_anymal/P2000 with 3 frames, float32-bytes depth, 100 Hz IMU and cam_time.npy.
GroundFixture WriteGroundFixture(const fs::path& traj) {
  GroundFixture g;
  fs::create_directories(traj / "image_lcam_front");
  fs::create_directories(traj / "depth_lcam_front");
  fs::create_directories(traj / "imu");
  std::ofstream pose(traj / "pose_lcam_front.txt");
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d", i);
    cv::Mat img(640, 640, CV_8UC3);
    cv::randu(img, 0, 256);
    cv::imwrite((traj / "image_lcam_front" / (std::string(name) + "_lcam_front.png")).string(), img);
    cv::Mat d(640, 640, CV_32FC1);
    cv::randu(d, 0.3, 80.0);
    ds::WritePngFloat32BytesDepth(
        (traj / "depth_lcam_front" / (std::string(name) + "_lcam_front_depth.png")).string(), d);
    g.depth.push_back(d);
    // Pose 0 is the identity rotation at (1, 2, 3) NED; the others are arbitrary.
    if (i == 0) pose << "1 2 3 0 0 0 1\n";
    else pose << i << " " << 2 * i << " -0.5 0.1 0.2 0.3 " << std::sqrt(1 - 0.14) << "\n";
  }
  for (int k = 0; k < 25; ++k) {
    g.imu_t.push_back(1.0 + 0.01 * k);
    for (int c = 0; c < 3; ++c) {
      g.acc.push_back(std::sin(0.3 * k + c) + (c == 2 ? -9.81 : 0));
      g.gyr.push_back(0.01 * std::cos(0.2 * k + c));
    }
  }
  g.cam_t = {1.0, 1.1, 1.2};
  WriteF64Npy(traj / "imu" / "imu_time.npy", {25}, g.imu_t);
  WriteF64Npy(traj / "imu" / "acc.npy", {25, 3}, g.acc);
  WriteF64Npy(traj / "imu" / "gyro.npy", {25, 3}, g.gyr);
  WriteF64Npy(traj / "imu" / "cam_time.npy", {3}, g.cam_t);
  std::ofstream(traj / "P2000_metadata.json") << "{\"robot\": \"anymal\", \"height\": 0.6}\n";
  return g;
}

TEST(TartanGroundReader, ReadsTheDocumentedLayout) {
  mdevio::test::TempDir dir;
  const fs::path traj = dir.path() / "Downtown" / "Data_anymal" / "P2000";
  const GroundFixture g = WriteGroundFixture(traj);
  const ds::Sequence seq = ds::ReadTartanAir(traj.string());
  EXPECT_EQ(seq.camera.width, 640);
  EXPECT_EQ(seq.camera.height, 640);
  EXPECT_EQ(seq.camera.fx, 320);
  EXPECT_EQ(seq.camera.cx, 320);
  EXPECT_EQ(seq.camera.cy, 320);
  ASSERT_EQ(seq.frames.size(), 3u);
  EXPECT_EQ(seq.frames[1].t_ns, 1'100'000'000);  // from cam_time.npy, not index / 10 Hz
  for (int i = 0; i < 3; ++i) {
    // .png depth of kind "float32 bytes" is detected from its pixel type.
    const cv::Mat d = ds::LoadFrameDepth(seq, i, ds::DepthSourceConfig{});
    EXPECT_EQ(cv::norm(d, g.depth[i], cv::NORM_INF), 0.0) << i;
  }
  ASSERT_EQ(seq.imu_records.size(), 25u);
  EXPECT_EQ(seq.imu_records[3].t_ns, 1'030'000'000);
  EXPECT_EQ(seq.imu_records[3].acc.z(), g.acc[3 * 3 + 2]);
  EXPECT_EQ(seq.imu_records[7].gyr.x(), g.gyr[3 * 7]);
  EXPECT_NEAR(seq.imu.rate_hz, 100.0, 1e-6);

  // Pose 0: identity NED attitude at (1, 2, 3) NED. In the z-up world (north, west, up) the
  // camera sits at (1, -2, -3), looks north (optical z), its x points east = -y_W, its y down.
  const auto& g0 = seq.ground_truth[0];
  EXPECT_TRUE(g0.p_w_b.isApprox(Eigen::Vector3d(1, -2, -3)));
  const Eigen::Matrix3d R = g0.q_w_b.toRotationMatrix();
  EXPECT_TRUE((R * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  EXPECT_TRUE((R * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  EXPECT_TRUE((R * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  // The IMU axes are the NED body axes: forward = optical z, right = optical x, down = optical y.
  const Eigen::Matrix3d R_c_i = seq.imu.T_b_i.linear();
  EXPECT_TRUE((R_c_i * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE((R_c_i * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE((R_c_i * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitY()));
}

TEST(TartanGroundReader, BadInput) {
  mdevio::test::TempDir dir;
  const fs::path traj = dir.path() / "P2000";
  WriteGroundFixture(traj);
  const std::string poses = (traj / "pose_lcam_front.txt").string();
  const auto lines = mdevio::test::ReadLines(poses);

  // A pose row with a missing column.
  mdevio::test::ReplaceLine(poses, 2, "1 2 -0.5 0.1 0.2 0.3");
  ds::DatasetError e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_EQ(e.file(), poses);
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "qw");
  // A non-numeric field.
  mdevio::test::ReplaceLine(poses, 2, "1 2 -0.5 0.1 x 0.3 0.9");
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "qy");
  // A non-unit quaternion.
  mdevio::test::ReplaceLine(poses, 2, "1 2 -0.5 0.5 0.5 0.5 0.9");
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("norm"), std::string::npos);
  // Fewer poses than camera times, and (without cam_time.npy) than images.
  mdevio::test::WriteLines(poses, {lines[0], lines[1]});
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("3 camera times for 2 poses"), std::string::npos)
      << e.what();
  fs::rename(traj / "imu" / "cam_time.npy", traj / "cam_time.npy.away");
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("frame index 2 has no pose"), std::string::npos) << e.what();
  fs::rename(traj / "cam_time.npy.away", traj / "imu" / "cam_time.npy");
  mdevio::test::WriteLines(poses, lines);
  EXPECT_NO_THROW(ds::ReadTartanAir(traj.string()));

  // IMU arrays of different lengths, and times that do not increase.
  WriteF64Npy(traj / "imu" / "gyro.npy", {24, 3}, std::vector<double>(72, 0.0));
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("gyro.npy 24"), std::string::npos) << e.what();
  WriteF64Npy(traj / "imu" / "gyro.npy", {25, 3}, std::vector<double>(75, 0.0));
  std::vector<double> t(25);
  for (int k = 0; k < 25; ++k) t[k] = 1.0 + 0.01 * k;
  t[10] = t[9];
  WriteF64Npy(traj / "imu" / "imu_time.npy", {25}, t);
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_EQ(e.field(), "row 10");
  EXPECT_NE(std::string(e.what()).find("duplicate"), std::string::npos);
  t[10] = 1.1;
  // An IMU array of the wrong shape.
  WriteF64Npy(traj / "imu" / "imu_time.npy", {25, 2}, std::vector<double>(50, 0.0));
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_EQ(e.field(), "shape");
  WriteF64Npy(traj / "imu" / "imu_time.npy", {25}, t);
  EXPECT_NO_THROW(ds::ReadTartanAir(traj.string()));

  // Malformed metadata json.
  std::ofstream(traj / "P2000_metadata.json") << "{\"robot\": [1, 2\n";
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos);
  fs::remove(traj / "P2000_metadata.json");

  // An image of the wrong size.
  cv::imwrite((traj / "image_lcam_front" / "000000_lcam_front.png").string(),
              cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)));
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("640x480, expected 640x640"), std::string::npos) << e.what();

  // No image folder at all.
  fs::remove_all(traj / "image_lcam_front");
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("TartanGround"), std::string::npos) << e.what();
}

TEST(TartanAirV1Reader, BadDepthFileAndMissingDepth) {
  mdevio::test::TempDir dir;
  const fs::path traj = dir.path() / "P000";
  fs::create_directories(traj / "image_left");
  fs::create_directories(traj / "depth_left");
  std::ofstream pose(traj / "pose_left.txt");
  for (int i = 0; i < 2; ++i) {
    const std::string n = i == 0 ? "000000" : "000001";
    cv::imwrite((traj / "image_left" / (n + "_left.png")).string(),
                cv::Mat(480, 640, CV_8UC3, cv::Scalar(i, 2, 3)));
    pose << "0 0 0 0 0 0 1\n";
  }
  pose.close();
  ds::WriteNpyDepth((traj / "depth_left" / "000000_left_depth.npy").string(),
                    cv::Mat(480, 640, CV_32FC1, 2.0f), ds::NpyFloat::kFloat32);
  // Frame 1 has no depth: fine by default, an error when depth is required.
  ds::Sequence seq = ds::ReadTartanAir(traj.string());
  EXPECT_EQ(seq.frames[1].t_ns, 100'000'000);  // index / 10 Hz
  EXPECT_TRUE(seq.frames[1].depth_path.empty());
  ds::TartanAirReaderOptions opt;
  opt.require_depth = true;
  ds::DatasetError e = CaptureError([&] { ds::ReadTartanAir(traj.string(), opt); });
  EXPECT_NE(std::string(e.what()).find("000001_left_depth.npy"), std::string::npos);
  // A float64 depth file is refused with the dtype named.
  WriteF64Npy(traj / "depth_left" / "000000_left_depth.npy", {480, 640},
              std::vector<double>(480 * 640, 1.0));
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_EQ(e.field(), "descr");
  // A depth map of the wrong size.
  ds::WriteNpyDepth((traj / "depth_left" / "000000_left_depth.npy").string(),
                    cv::Mat(240, 320, CV_32FC1, 2.0f), ds::NpyFloat::kFloat32);
  e = CaptureError([&] { ds::ReadTartanAir(traj.string()); });
  EXPECT_NE(std::string(e.what()).find("320x240, expected 640x480"), std::string::npos);
}

}  // namespace
