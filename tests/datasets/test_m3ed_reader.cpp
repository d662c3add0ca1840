// M3ED reader on HDF5 fixtures with the structure of M3ED's files (written by the test itself:
// the real files cannot be downloaded here): values, the microsecond time unit, calibration from
// the calib groups or from a Kalibr YAML, images on demand, and malformed files.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/datasets/hdf5_file.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/euroc_writer.h"
#include "mdevio/datasets/m3ed_reader.h"

namespace fs = std::filesystem;
namespace ds = mdevio::datasets;
using mdevio::test::CaptureError;

namespace {

constexpr int kW = 32, kH = 24, kN = 4, kM = 40;
constexpr int64_t kT0Us = 1'000'000;  // M3ED times start near 0 after retiming

struct FixtureOptions {
  bool omit_omega = false;
  bool omit_calib = false;
  bool float_times = false;
  int extra_image_times = 0;
  int64_t time_scale = 1;  // 1000 writes nanoseconds instead of microseconds
  bool duplicate_image_time = false;
  int resolution_width = kW;
  std::string distortion_model = "radtan";
  bool nan_imu_row = true;
};

Eigen::Matrix4d TestTransform(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

std::vector<double> RowMajor(const Eigen::Matrix4d& m) {
  std::vector<double> v;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v.push_back(m(r, c));
  return v;
}

const Eigen::Matrix4d kTplCam = TestTransform(0.3, {1, 2, 3}, {0.1, -0.05, 0.02});
const Eigen::Matrix4d kTplImu = TestTransform(-1.2, {0, 1, 1}, {0.03, 0.07, -0.11});

uint8_t Pixel(int n, int r, int c) { return static_cast<uint8_t>((7 * n + 3 * r + 5 * c) % 256); }

void WriteFixture(const std::string& path, const FixtureOptions& o = {}) {
  ds::Hdf5File f(path, ds::Hdf5File::Mode::kCreate);
  std::vector<uint8_t> pixels;
  for (int n = 0; n < kN; ++n)
    for (int r = 0; r < kH; ++r)
      for (int c = 0; c < kW; ++c) pixels.push_back(Pixel(n, r, c));
  f.WriteUint8("/ovc/left/data", {kN, kH, kW, 1}, pixels, 1);  // chunked per image, as M3ED
  std::vector<int64_t> ts;
  for (int n = 0; n < kN + o.extra_image_times; ++n) ts.push_back((kT0Us + 40000 * n) * o.time_scale);
  if (o.duplicate_image_time) ts[2] = ts[1];
  if (o.float_times) {
    f.WriteDoubles("/ovc/ts", {ts.size()}, std::vector<double>(ts.begin(), ts.end()));
  } else {
    f.WriteInt64("/ovc/ts", {ts.size()}, ts);
  }
  std::vector<double> acc, omega;
  std::vector<int64_t> its;
  for (int k = 0; k < kM; ++k) {
    its.push_back((kT0Us + 2500 * k) * o.time_scale);
    for (int c = 0; c < 3; ++c) {
      acc.push_back(0.1 * k + c + (c == 2 ? 9.81 : 0));
      omega.push_back(0.001 * k - 0.01 * c);
    }
  }
  if (o.nan_imu_row) acc[3 * 5 + 1] = std::numeric_limits<double>::quiet_NaN();
  f.WriteDoubles("/ovc/imu/accel", {kM, 3}, acc);
  if (!o.omit_omega) f.WriteDoubles("/ovc/imu/omega", {kM, 3}, omega);
  f.WriteInt64("/ovc/imu/ts", {kM}, its);
  if (!o.omit_calib) {
    f.WriteString("/ovc/left/calib/camera_model", "pinhole");
    f.WriteString("/ovc/left/calib/distortion_model", o.distortion_model);
    f.WriteDoubles("/ovc/left/calib/intrinsics", {4}, {30.5, 30.25, 15.75, 11.5});
    f.WriteDoubles("/ovc/left/calib/distortion_coeffs", {4}, {-0.1, 0.01, 1e-4, -2e-4});
    f.WriteInt64("/ovc/left/calib/resolution", {2}, {o.resolution_width, kH});
    f.WriteDoubles("/ovc/left/calib/T_to_prophesee_left", {4, 4}, RowMajor(kTplCam));
    f.WriteDoubles("/ovc/imu/calib/T_to_prophesee_left", {4, 4}, RowMajor(kTplImu));
  }
}

TEST(M3edReader, ReadsTheFixture) {
  mdevio::test::TempDir dir;
  const std::string path = (dir.path() / "spot_outdoor_day.h5").string();
  WriteFixture(path);
  const ds::Sequence seq = ds::ReadM3ed(path);
  EXPECT_EQ(seq.name, "spot_outdoor_day");
  ASSERT_EQ(seq.frames.size(), static_cast<std::size_t>(kN));
  // Microseconds become nanoseconds.
  EXPECT_EQ(seq.frames[0].t_ns, kT0Us * 1000);
  EXPECT_EQ(seq.frames[3].t_ns, (kT0Us + 120000) * 1000);
  EXPECT_NEAR(seq.camera.rate_hz, 25.0, 1e-9);
  // Calibration from the calib groups.
  EXPECT_EQ(seq.camera.width, kW);
  EXPECT_EQ(seq.camera.height, kH);
  EXPECT_EQ(seq.camera.fx, 30.5);
  EXPECT_EQ(seq.camera.cy, 11.5);
  EXPECT_EQ(seq.camera.distortion_model, "radtan");
  EXPECT_EQ(seq.camera.distortion, (std::vector<double>{-0.1, 0.01, 1e-4, -2e-4}));
  const Eigen::Matrix4d T_imu_cam = kTplImu.inverse() * kTplCam;
  EXPECT_LT((seq.camera.T_b_c.matrix() - T_imu_cam).norm(), 1e-12);
  // IMU: the NaN row is skipped, the rest is exact.
  ASSERT_EQ(seq.imu_records.size(), static_cast<std::size_t>(kM - 1));
  EXPECT_EQ(seq.imu_records[4].t_ns, (kT0Us + 2500 * 4) * 1000);
  EXPECT_EQ(seq.imu_records[5].t_ns, (kT0Us + 2500 * 6) * 1000);
  EXPECT_EQ(seq.imu_records[5].acc.x(), 0.1 * 6);
  EXPECT_EQ(seq.imu_records[5].gyr.z(), 0.001 * 6 - 0.02);
  EXPECT_NEAR(seq.imu.rate_hz, 400.0, 1e-9);
  EXPECT_EQ(seq.imu.acc_n, 1.372e-3);  // M3ED's VN-100 values when no IMU yaml is given
  EXPECT_EQ(seq.imu.gyr_w, 4.0e-6);
  // Images on demand through the common loader.
  for (int n = 0; n < kN; ++n) {
    const cv::Mat img = ds::LoadFrameImage(seq, n);
    ASSERT_EQ(img.type(), CV_8UC1);
    ASSERT_EQ(img.cols, kW);
    ASSERT_EQ(img.rows, kH);
    EXPECT_EQ(img.at<uint8_t>(5, 7), Pixel(n, 5, 7));
    EXPECT_EQ(img.at<uint8_t>(kH - 1, kW - 1), Pixel(n, kH - 1, kW - 1));
  }
}

// Other VIO systems read EuRoC folders: an M3ED sequence converts with WriteEuroc unchanged.
TEST(M3edReader, ConvertsToEuroc) {
  mdevio::test::TempDir dir;
  const std::string path = (dir.path() / "seq.h5").string();
  WriteFixture(path);
  const ds::Sequence m3ed = ds::ReadM3ed(path);
  ds::WriteEuroc(m3ed, (dir.path() / "euroc").string());
  const ds::Sequence euroc = ds::ReadEuroc((dir.path() / "euroc").string());
  ASSERT_EQ(euroc.frames.size(), m3ed.frames.size());
  ASSERT_EQ(euroc.imu_records.size(), m3ed.imu_records.size());
  EXPECT_TRUE(euroc.camera.T_b_c.matrix() == m3ed.camera.T_b_c.matrix());
  EXPECT_EQ(euroc.imu.acc_n, m3ed.imu.acc_n);
  for (std::size_t k = 0; k < m3ed.imu_records.size(); ++k) {
    EXPECT_EQ(euroc.imu_records[k].t_ns, m3ed.imu_records[k].t_ns);
    EXPECT_TRUE(euroc.imu_records[k].acc == m3ed.imu_records[k].acc);
  }
  for (std::size_t n = 0; n < m3ed.frames.size(); ++n) {
    EXPECT_EQ(euroc.frames[n].t_ns, m3ed.frames[n].t_ns);
    EXPECT_EQ(cv::norm(ds::LoadFrameImage(euroc, n), ds::LoadFrameImage(m3ed, n), cv::NORM_INF), 0);
  }
}

TEST(M3edReader, CalibrationFromKalibrYaml) {
  mdevio::test::TempDir dir;
  const std::string path = (dir.path() / "seq.h5").string();
  FixtureOptions o;
  o.omit_calib = true;
  WriteFixture(path, o);
  const ds::DatasetError e = CaptureError([&] { ds::ReadM3ed(path); });
  EXPECT_NE(std::string(e.what()).find("camchain_yaml"), std::string::npos) << e.what();

  const Eigen::Matrix4d T_cam_imu = TestTransform(0.7, {0, 0, 1}, {0.01, 0.02, 0.03});
  const std::string yaml = (dir.path() / "camchain-imucam.yaml").string();
  {
    std::ofstream y(yaml);
    y << "cam0:\n  camera_model: pinhole\n  intrinsics: [1, 1, 1, 1]\n"
      << "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n"
      << "  resolution: [1280, 720]\n  rostopic: /prophesee/left/events\n"
      << "cam2:\n  camera_model: pinhole\n  intrinsics: [30.5, 30.25, 15.75, 11.5]\n"
      << "  distortion_model: equidistant\n  distortion_coeffs: [0.1, 0.2, 0.3, 0.4]\n"
      << "  resolution: [32, 24]\n  rostopic: /ovc/left/image_mono/compressed\n  T_cam_imu:\n";
    for (int r = 0; r < 4; ++r) {
      y << "  - [";
      for (int c = 0; c < 4; ++c) y << (c ? ", " : "") << T_cam_imu(r, c);
      y << "]\n";
    }
  }
  const std::string imu_yaml = (dir.path() / "imu.yaml").string();
  std::ofstream(imu_yaml) << "accelerometer_noise_density: 0.002\naccelerometer_random_walk: "
                             "0.0003\ngyroscope_noise_density: 0.0004\ngyroscope_random_walk: "
                             "0.00005\nupdate_rate: 400.0\n";
  ds::M3edReaderOptions opt;
  opt.camchain_yaml = yaml;
  opt.imu_yaml = imu_yaml;
  const ds::Sequence seq = ds::ReadM3ed(path, opt);
  EXPECT_EQ(seq.camera.distortion_model, "equidistant");  // cam2, found by its rostopic
  EXPECT_EQ(seq.camera.fx, 30.5);
  EXPECT_LT((seq.camera.T_b_c.matrix() - T_cam_imu.inverse()).norm(), 1e-5);  // yaml precision
  EXPECT_EQ(seq.imu.acc_n, 0.002);
  EXPECT_EQ(seq.imu.gyr_w, 0.00005);

  // A missing key in the YAML is named with its camera.
  mdevio::test::RemoveLinesStartingWith(yaml, "  distortion_coeffs: [0.1");
  const ds::DatasetError e2 = CaptureError([&] { ds::ReadM3ed(path, opt); });
  EXPECT_EQ(e2.file(), yaml);
  EXPECT_EQ(e2.field(), "cam2.distortion_coeffs");
}

struct BadCase {
  const char* name;
  FixtureOptions options;
  const char* expected_field;    // "" = not checked
  const char* expected_message;  // substring of what()
};

TEST(M3edReader, MalformedFiles) {
  const auto with = [](auto edit) {
    FixtureOptions o;
    edit(o);
    return o;
  };
  const BadCase cases[] = {
      {"missing omega", with([](auto& o) { o.omit_omega = true; }), "/ovc/imu/omega",
       "does not exist"},
      {"float times", with([](auto& o) { o.float_times = true; }), "/ovc/ts",
       "expected integer timestamps"},
      {"more times than images", with([](auto& o) { o.extra_image_times = 2; }), "/ovc/ts",
       "6 timestamps for 4 images"},
      {"duplicate time", with([](auto& o) { o.duplicate_image_time = true; }), "/ovc/ts[2]",
       "duplicate timestamp"},
      {"nanoseconds, not microseconds", with([](auto& o) { o.time_scale = 1000; }), "/ovc/ts",
       "implausible"},
      {"resolution differs from the images", with([](auto& o) { o.resolution_width = 40; }),
       "/ovc/left/data", "images are 32x24, calibration resolution is 40x24"},
      {"unsupported distortion", with([](auto& o) { o.distortion_model = "fov"; }),
       "/ovc/left/calib/distortion_model", "'fov'"},
  };
  for (const BadCase& c : cases) {
    mdevio::test::TempDir dir;
    const std::string path = (dir.path() / "bad.h5").string();
    WriteFixture(path, c.options);
    const ds::DatasetError e = CaptureError([&] { ds::ReadM3ed(path); });
    EXPECT_EQ(e.file(), path) << c.name;
    if (*c.expected_field) {
      EXPECT_EQ(e.field(), c.expected_field) << c.name;
    }
    EXPECT_NE(std::string(e.what()).find(c.expected_message), std::string::npos)
        << c.name << ": " << e.what();
  }
}

TEST(M3edReader, NotAnHdf5File) {
  mdevio::test::TempDir dir;
  const std::string path = (dir.path() / "x.h5").string();
  std::ofstream(path) << "plain text";
  ds::DatasetError e = CaptureError([&] { ds::ReadM3ed(path); });
  EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos);
  e = CaptureError([&] { ds::ReadM3ed((dir.path() / "none.h5").string()); });
  EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
}

}  // namespace
