// EurocWriter: a written sequence reads back with identical values (numbers, calibration,
// images, depth), its sensor.yaml files are readable by OpenCV's FileStorage (what Kimera-VIO
// uses), and misuse is refused with a clear error.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>

#include "datasets/synthetic_sequence.h"
#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/euroc_writer.h"
#include "mdevio/datasets/image_io.h"

namespace fs = std::filesystem;
namespace ds = mdevio::datasets;
using mdevio::test::CaptureError;

namespace {

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

void ExpectSameSequence(const ds::Sequence& expected, const ds::Sequence& got) {
  const auto& c0 = expected.camera;
  const auto& c1 = got.camera;
  EXPECT_EQ(c1.width, c0.width);
  EXPECT_EQ(c1.height, c0.height);
  EXPECT_EQ(c1.fx, c0.fx);
  EXPECT_EQ(c1.fy, c0.fy);
  EXPECT_EQ(c1.cx, c0.cx);
  EXPECT_EQ(c1.cy, c0.cy);
  EXPECT_EQ(c1.rate_hz, c0.rate_hz);
  EXPECT_EQ(c1.distortion_model, c0.distortion_model);
  EXPECT_EQ(c1.distortion, c0.distortion);
  EXPECT_TRUE(c1.T_b_c.matrix() == c0.T_b_c.matrix()) << c1.T_b_c.matrix();
  EXPECT_EQ(got.imu.acc_n, expected.imu.acc_n);
  EXPECT_EQ(got.imu.gyr_n, expected.imu.gyr_n);
  EXPECT_EQ(got.imu.acc_w, expected.imu.acc_w);
  EXPECT_EQ(got.imu.gyr_w, expected.imu.gyr_w);
  EXPECT_EQ(got.imu.rate_hz, expected.imu.rate_hz);

  ASSERT_EQ(got.frames.size(), expected.frames.size());
  for (std::size_t i = 0; i < got.frames.size(); ++i)
    EXPECT_EQ(got.frames[i].t_ns, expected.frames[i].t_ns);
  ASSERT_EQ(got.imu_records.size(), expected.imu_records.size());
  for (std::size_t i = 0; i < got.imu_records.size(); ++i) {
    EXPECT_EQ(got.imu_records[i].t_ns, expected.imu_records[i].t_ns);
    EXPECT_TRUE(got.imu_records[i].acc == expected.imu_records[i].acc) << i;  // bit-exact
    EXPECT_TRUE(got.imu_records[i].gyr == expected.imu_records[i].gyr) << i;
  }
  ASSERT_EQ(got.ground_truth.size(), expected.ground_truth.size());
  for (std::size_t i = 0; i < got.ground_truth.size(); ++i) {
    const auto& g0 = expected.ground_truth[i];
    const auto& g1 = got.ground_truth[i];
    EXPECT_EQ(g1.t_ns, g0.t_ns);
    EXPECT_TRUE(g1.p_w_b == g0.p_w_b) << i;
    EXPECT_TRUE(g1.v_w == g0.v_w) << i;
    EXPECT_TRUE(g1.bg == g0.bg) << i;
    EXPECT_TRUE(g1.ba == g0.ba) << i;
    // The reader re-normalizes quaternions: at most a rounding step of a unit quaternion.
    EXPECT_LT((g1.q_w_b.coeffs() - g0.q_w_b.coeffs()).cwiseAbs().maxCoeff(), 1e-15) << i;
  }
}

TEST(EurocWriter, RoundTripGivesIdenticalValuesImagesAndDepth) {
  mdevio::test::TempDir dir;
  const mdevio::test::SyntheticEuroc data = mdevio::test::WriteSyntheticEuroc(dir.str());
  const ds::Sequence got = ds::ReadEuroc(dir.str());
  ExpectSameSequence(data.seq, got);
  for (std::size_t i = 0; i < got.frames.size(); ++i)
    EXPECT_TRUE(SameImage(ds::LoadFrameImage(got, i), data.images[i])) << "frame " << i;

  // The depth extra in mav0/depth0, matched to frames by the timestamp in the file name.
  ds::Sequence with_depth = got;
  ds::DepthSourceConfig cfg;
  cfg.folder = "mav0/depth0/data";
  ds::AttachDepthMaps(with_depth, cfg);
  for (std::size_t i = 0; i < got.frames.size(); ++i)
    EXPECT_TRUE(SameImage(ds::LoadFrameDepth(with_depth, i, cfg), data.depths[i])) << i;
  // And its data.csv lists the same timestamps as cam0's, one file per frame.
  const auto depth_csv = mdevio::test::ReadLines((dir.path() / "mav0/depth0/data.csv").string());
  ASSERT_EQ(depth_csv.size(), data.seq.frames.size() + 1);
  EXPECT_EQ(depth_csv[0], "#timestamp [ns],filename");
  for (std::size_t i = 0; i < data.seq.frames.size(); ++i) {
    const std::string t = std::to_string(data.seq.frames[i].t_ns);
    EXPECT_EQ(depth_csv[i + 1], t + "," + t + ".npy");
  }

  // A whole-Sequence write of what was read (images and depth copied) reads back the same.
  mdevio::test::TempDir dir2;
  ds::WriteEuroc(with_depth, dir2.str());
  ds::Sequence again = ds::ReadEuroc(dir2.str());
  ExpectSameSequence(data.seq, again);
  for (std::size_t i = 0; i < again.frames.size(); ++i)
    EXPECT_TRUE(SameImage(ds::LoadFrameImage(again, i), data.images[i])) << i;
  cfg.folder = "mav0/depth0/data";
  ds::AttachDepthMaps(again, cfg);
  EXPECT_TRUE(SameImage(ds::LoadFrameDepth(again, 2, cfg), data.depths[2]));
}

TEST(EurocWriter, EquidistantAndColorFramesRoundTrip) {
  mdevio::test::TempDir dir;
  ds::CameraCalibration cam = mdevio::test::SyntheticCamera();
  cam.distortion_model = "equidistant";
  cam.distortion = {0.01, -0.002, 3e-4, -4e-5};
  ds::ImuCalibration imu;
  imu.T_b_i.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  cv::Mat color(cam.height, cam.width, CV_8UC3);
  cv::randu(color, 0, 256);
  {
    ds::EurocWriter w(dir.str(), cam, imu);
    w.AddFrame(1000, color);
    ds::ImuRecord r;
    r.t_ns = 1000;
    w.AddImu(r);
  }  // the destructor closes
  const ds::Sequence s = ds::ReadEuroc(dir.str());
  EXPECT_EQ(s.camera.distortion_model, "equidistant");
  EXPECT_EQ(s.camera.distortion, cam.distortion);
  EXPECT_TRUE(s.imu.T_b_i.matrix() == imu.T_b_i.matrix());
  EXPECT_TRUE(SameImage(ds::LoadFrameImage(s, 0, ds::ImageColor::kColor), color));
}

TEST(EurocWriter, SensorYamlIsReadableByOpenCvFileStorage) {
  mdevio::test::TempDir dir;
  const auto data = mdevio::test::WriteSyntheticEuroc(dir.str(), 2);
  cv::FileStorage fs((dir.path() / "mav0/cam0/sensor.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  std::vector<double> intrinsics, dist, tbs;
  std::vector<int> res;
  fs["intrinsics"] >> intrinsics;
  fs["distortion_coefficients"] >> dist;
  fs["resolution"] >> res;
  fs["T_BS"]["data"] >> tbs;
  EXPECT_EQ(std::string(fs["distortion_model"]), "radial-tangential");
  ASSERT_EQ(intrinsics.size(), 4u);
  EXPECT_NEAR(intrinsics[0], data.seq.camera.fx, 1e-12);
  EXPECT_EQ(res, (std::vector<int>{64, 48}));
  ASSERT_EQ(tbs.size(), 16u);
  EXPECT_NEAR(tbs[3], data.seq.camera.T_b_c(0, 3), 1e-15);
  cv::FileStorage fi((dir.path() / "mav0/imu0/sensor.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fi.isOpened());
  EXPECT_NEAR(double(fi["gyroscope_noise_density"]), 1.6968e-04, 1e-18);
}

TEST(EurocWriter, RefusesMisuse) {
  mdevio::test::TempDir dir;
  const ds::CameraCalibration cam = mdevio::test::SyntheticCamera();
  ds::EurocWriter w(dir.str(), cam, ds::ImuCalibration{});
  const cv::Mat img(cam.height, cam.width, CV_8UC1, cv::Scalar(1));
  w.AddFrame(100, img);
  ds::DatasetError e = CaptureError([&] { w.AddFrame(100, img); });
  EXPECT_NE(std::string(e.what()).find("does not increase"), std::string::npos) << e.what();
  e = CaptureError([&] { w.AddFrame(200, cv::Mat(10, 10, CV_8UC1)); });
  EXPECT_NE(std::string(e.what()).find("calibration says 64x48"), std::string::npos);
  e = CaptureError([&] { w.AddFrame(300, cv::Mat(cam.height, cam.width, CV_16UC1)); });
  EXPECT_NE(std::string(e.what()).find("8-bit"), std::string::npos);
  ds::ImuRecord r;
  r.t_ns = 5;
  w.AddImu(r);
  e = CaptureError([&] { w.AddImu(r); });
  EXPECT_EQ(e.file(), (dir.path() / "mav0/imu0/data.csv").string());
  e = CaptureError([&] {
    w.AddDepth("imu0", 100, cv::Mat(cam.height, cam.width, CV_32FC1, 1.0f),
               ds::DepthWriteFormat::kNpyFloat32);
  });
  EXPECT_NE(std::string(e.what()).find("clashes"), std::string::npos);
  e = CaptureError([&] {
    w.AddDepth("depth0", 100, cv::Mat(cam.height, cam.width, CV_32FC1, 1000.0f),
               ds::DepthWriteFormat::kPng16, 0.001);
  });
  EXPECT_NE(std::string(e.what()).find("16-bit range"), std::string::npos);
  w.Close();
  // A second writer into the same folder is refused unless overwrite is set.
  e = CaptureError([&] { ds::EurocWriter w2(dir.str(), cam, ds::ImuCalibration{}); });
  EXPECT_NE(std::string(e.what()).find("already exists"), std::string::npos);
  ds::EurocWriterOptions opt;
  opt.overwrite = true;
  EXPECT_NO_THROW(ds::EurocWriter(dir.str(), cam, ds::ImuCalibration{}, opt));
}

}  // namespace
