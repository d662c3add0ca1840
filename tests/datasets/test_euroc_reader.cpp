// EuRoC reader: the real EuRoC files in ../shared/data/euroc_micro read unchanged, and every kind
// of malformed input gives a DatasetError that names the file, the line and the field.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "datasets/synthetic_sequence.h"
#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/image_io.h"

namespace fs = std::filesystem;
using mdevio::datasets::DatasetError;
using mdevio::datasets::ReadEuroc;
using mdevio::datasets::Sequence;
using mdevio::test::CaptureError;

namespace {

const std::string kMicro = std::string(MDEVIO_SHARED_DATA) + "/euroc_micro";

TEST(EurocReader, ReadsRealEurocMicroUnchanged) {
  if (!fs::is_directory(kMicro + "/mav0"))
    GTEST_SKIP() << "reference data absent: " << kMicro << " (see ../shared/data/README.md)";
  const Sequence seq = ReadEuroc(kMicro);

  // cam0/sensor.yaml, values as printed in the file.
  EXPECT_EQ(seq.camera.width, 752);
  EXPECT_EQ(seq.camera.height, 480);
  EXPECT_EQ(seq.camera.fx, 458.654);
  EXPECT_EQ(seq.camera.fy, 457.296);
  EXPECT_EQ(seq.camera.cx, 367.215);
  EXPECT_EQ(seq.camera.cy, 248.375);
  EXPECT_EQ(seq.camera.rate_hz, 20);
  EXPECT_EQ(seq.camera.distortion_model, "radtan");
  ASSERT_EQ(seq.camera.distortion.size(), 4u);
  EXPECT_EQ(seq.camera.distortion[0], -0.28340811);
  EXPECT_EQ(seq.camera.distortion[1], 0.07395907);
  EXPECT_EQ(seq.camera.distortion[2], 0.00019359);
  EXPECT_EQ(seq.camera.distortion[3], 1.76187114e-05);
  const Eigen::Matrix4d& T = seq.camera.T_b_c.matrix();
  EXPECT_EQ(T(0, 0), 0.0148655429818);
  EXPECT_EQ(T(0, 1), -0.999880929698);
  EXPECT_EQ(T(0, 3), -0.0216401454975);
  EXPECT_EQ(T(1, 3), -0.064676986768);
  EXPECT_EQ(T(2, 0), -0.0257744366974);
  EXPECT_EQ(T(2, 3), 0.00981073058949);
  EXPECT_EQ(T(3, 3), 1.0);

  // imu0/sensor.yaml.
  EXPECT_EQ(seq.imu.gyr_n, 1.6968e-04);
  EXPECT_EQ(seq.imu.gyr_w, 1.9393e-05);
  EXPECT_EQ(seq.imu.acc_n, 2.0e-3);
  EXPECT_EQ(seq.imu.acc_w, 3.0e-3);
  EXPECT_EQ(seq.imu.rate_hz, 200);
  EXPECT_TRUE(seq.imu.T_b_i.matrix().isIdentity(0.0));

  // Counts from the files themselves: every row, nothing dropped.
  const int n_frames = mdevio::test::CountDataLines(kMicro + "/mav0/cam0/data.csv");
  const int n_imu = mdevio::test::CountDataLines(kMicro + "/mav0/imu0/data.csv");
  EXPECT_EQ(n_frames, 95);
  EXPECT_EQ(static_cast<int>(seq.frames.size()), n_frames);
  EXPECT_EQ(static_cast<int>(seq.imu_records.size()), n_imu);
  EXPECT_TRUE(seq.ground_truth.empty()) << "euroc_micro has no ground-truth data.csv";

  // Spot checks: first and last frame, first and last IMU row, as in the csv files.
  EXPECT_EQ(seq.frames.front().t_ns, 1403715273262142976);
  EXPECT_EQ(fs::path(seq.frames.front().image_path).filename(), "1403715273262142976.png");
  EXPECT_TRUE(fs::path(seq.frames.front().image_path).is_absolute());
  const auto& i0 = seq.imu_records.front();
  EXPECT_EQ(i0.t_ns, 1403715273262142976);
  EXPECT_EQ(i0.gyr.x(), -0.0020943951023931952);
  EXPECT_EQ(i0.gyr.y(), 0.017453292519943295);
  EXPECT_EQ(i0.gyr.z(), 0.07749261878854824);
  EXPECT_EQ(i0.acc.x(), 9.0874956666666655);
  EXPECT_EQ(i0.acc.y(), 0.13075533333333333);
  EXPECT_EQ(i0.acc.z(), -3.6938381666666662);
  const auto& il = seq.imu_records.back();
  EXPECT_EQ(il.t_ns, 1403715418857143040);
  EXPECT_EQ(il.acc.x(), 9.1610455416666667);
  EXPECT_EQ(il.gyr.z(), 0.074001960284559576);

  // Images on demand, with the calibrated size.
  const cv::Mat img = mdevio::datasets::LoadFrameImage(seq, 94);
  EXPECT_EQ(img.cols, 752);
  EXPECT_EQ(img.rows, 480);
  EXPECT_EQ(img.type(), CV_8UC1);
}

TEST(EurocReader, AcceptsTheMav0FolderItselfAndChecksAllImages) {
  if (!fs::is_directory(kMicro + "/mav0"))
    GTEST_SKIP() << "reference data absent: " << kMicro;
  mdevio::datasets::EurocReaderOptions opt;
  opt.check_all_image_sizes = true;
  const Sequence seq = ReadEuroc(kMicro + "/mav0", opt);
  EXPECT_EQ(seq.frames.size(), 95u);
}

// Bad input, each on a fresh synthetic folder written by EurocWriter.
class EurocBadInput : public ::testing::Test {
 protected:
  void SetUp() override { data_ = mdevio::test::WriteSyntheticEuroc(dir_.str()); }
  std::string Mav0(const std::string& rel) const { return (dir_.path() / "mav0" / rel).string(); }
  DatasetError ReadError() const {
    return CaptureError([&] { ReadEuroc(dir_.str()); });
  }

  mdevio::test::TempDir dir_;
  mdevio::test::SyntheticEuroc data_;
};

TEST_F(EurocBadInput, TheUntouchedFixtureReads) {
  EXPECT_NO_THROW(ReadEuroc(dir_.str()));  // so that each failure below is the edit's doing
}

TEST_F(EurocBadInput, MissingColumn) {
  mdevio::test::ReplaceLine(Mav0("imu0/data.csv"), 4, "1403715273272142976,0.1,0.2,0.3,1,2");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("imu0/data.csv"));
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "a_RS_S_z [m s^-2]");
  EXPECT_NE(std::string(e.what()).find("missing column"), std::string::npos) << e.what();
}

TEST_F(EurocBadInput, ExtraColumn) {
  mdevio::test::ReplaceLine(Mav0("imu0/data.csv"), 3, "1403715273267142976,0.1,0.2,0.3,1,2,3,4");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("8 columns, expected 7"), std::string::npos) << e.what();
}

TEST_F(EurocBadInput, NonNumericField) {
  mdevio::test::ReplaceLine(Mav0("imu0/data.csv"), 5, "1403715273282142976,0.1,abc,0.3,1,2,3");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("imu0/data.csv"));
  EXPECT_EQ(e.line(), 5);
  EXPECT_EQ(e.field(), "w_RS_S_y [rad s^-1]");
  EXPECT_NE(std::string(e.what()).find("'abc' is not a number"), std::string::npos) << e.what();
}

TEST_F(EurocBadInput, NonIntegerTimestamp) {
  mdevio::test::ReplaceLine(Mav0("cam0/data.csv"), 2, "1403715273.26,1403715273262142976.png");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "timestamp [ns]");
}

TEST_F(EurocBadInput, NonMonotonicTimestamps) {
  const int64_t t1 = data_.seq.frames[1].t_ns;
  // Frame 2 (line 4) gets a time before frame 1, its image file renamed to match.
  const int64_t bad = t1 - 1;
  fs::rename(Mav0("cam0/data/" + std::to_string(data_.seq.frames[2].t_ns) + ".png"),
             Mav0("cam0/data/" + std::to_string(bad) + ".png"));
  mdevio::test::ReplaceLine(Mav0("cam0/data.csv"), 4,
                            std::to_string(bad) + "," + std::to_string(bad) + ".png");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("cam0/data.csv"));
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "timestamp [ns]");
  EXPECT_NE(std::string(e.what()).find("earlier than the previous"), std::string::npos);
}

TEST_F(EurocBadInput, DuplicateTimestamps) {
  const auto& r = data_.seq.imu_records[1];
  mdevio::test::ReplaceLine(Mav0("imu0/data.csv"), 4, std::to_string(r.t_ns) + ",0,0,0,0,0,0");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(std::string(e.what()).find("duplicate timestamp"), std::string::npos) << e.what();
}

TEST_F(EurocBadInput, MissingImageFile) {
  fs::remove(Mav0("cam0/data/" + std::to_string(data_.seq.frames[3].t_ns) + ".png"));
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("cam0/data.csv"));
  EXPECT_EQ(e.line(), 5);
  EXPECT_EQ(e.field(), "filename");
  EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
}

TEST_F(EurocBadInput, ImageOfTheWrongSize) {
  const std::string first = Mav0("cam0/data/" + std::to_string(data_.seq.frames[0].t_ns) + ".png");
  cv::imwrite(first, cv::Mat(32, 32, CV_8UC1, cv::Scalar(7)));
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), first);
  EXPECT_NE(std::string(e.what()).find("32x32, expected 64x48"), std::string::npos) << e.what();

  // Only the first image is decoded by default; a later one is caught with check_all_image_sizes.
  cv::imwrite(first, data_.images[0]);
  const std::string last = Mav0("cam0/data/" + std::to_string(data_.seq.frames[4].t_ns) + ".png");
  cv::imwrite(last, cv::Mat(10, 20, CV_8UC1, cv::Scalar(7)));
  EXPECT_NO_THROW(ReadEuroc(dir_.str()));
  mdevio::datasets::EurocReaderOptions opt;
  opt.check_all_image_sizes = true;
  const DatasetError e2 = CaptureError([&] { ReadEuroc(dir_.str(), opt); });
  EXPECT_EQ(e2.file(), last);
}

TEST_F(EurocBadInput, MissingYamlKey) {
  mdevio::test::RemoveLinesStartingWith(Mav0("cam0/sensor.yaml"), "intrinsics:");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("cam0/sensor.yaml"));
  EXPECT_EQ(e.field(), "intrinsics");
  EXPECT_NE(std::string(e.what()).find("missing key"), std::string::npos);
}

TEST_F(EurocBadInput, MissingImuNoiseKey) {
  mdevio::test::RemoveLinesStartingWith(Mav0("imu0/sensor.yaml"), "gyroscope_random_walk:");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("imu0/sensor.yaml"));
  EXPECT_EQ(e.field(), "gyroscope_random_walk");
}

TEST_F(EurocBadInput, NonNumericYamlValueAndWrongListLength) {
  auto lines = mdevio::test::ReadLines(Mav0("cam0/sensor.yaml"));
  int rate_line = 0;
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind("rate_hz:", 0) == 0) rate_line = static_cast<int>(i) + 1;
  ASSERT_GT(rate_line, 0);
  mdevio::test::ReplaceLine(Mav0("cam0/sensor.yaml"), rate_line, "rate_hz: fast");
  DatasetError e = ReadError();
  EXPECT_EQ(e.field(), "rate_hz");
  EXPECT_EQ(e.line(), rate_line);
  EXPECT_NE(std::string(e.what()).find("'fast' is not a number"), std::string::npos);

  mdevio::test::ReplaceLine(Mav0("cam0/sensor.yaml"), rate_line, "rate_hz: 20");
  mdevio::test::RemoveLinesStartingWith(Mav0("cam0/sensor.yaml"), "distortion_coefficients:");
  auto l2 = mdevio::test::ReadLines(Mav0("cam0/sensor.yaml"));
  l2.push_back("distortion_coefficients: [0.1, 0.2, 0.3]");
  mdevio::test::WriteLines(Mav0("cam0/sensor.yaml"), l2);
  e = ReadError();
  EXPECT_EQ(e.field(), "distortion_coefficients");
  EXPECT_NE(std::string(e.what()).find("expected 4 values, found 3"), std::string::npos);
}

TEST_F(EurocBadInput, UnsupportedDistortionModel) {
  mdevio::test::RemoveLinesStartingWith(Mav0("cam0/sensor.yaml"), "distortion_model:");
  auto l = mdevio::test::ReadLines(Mav0("cam0/sensor.yaml"));
  l.push_back("distortion_model: fov");
  mdevio::test::WriteLines(Mav0("cam0/sensor.yaml"), l);
  const DatasetError e = ReadError();
  EXPECT_EQ(e.field(), "distortion_model");
  EXPECT_NE(std::string(e.what()).find("'fov'"), std::string::npos);
}

TEST_F(EurocBadInput, NonRigidExtrinsic) {
  auto lines = mdevio::test::ReadLines(Mav0("cam0/sensor.yaml"));
  for (auto& l : lines)
    if (l.find("data: [") != std::string::npos)
      l = "  data: [2, 0, 0, 0,";  // the first row now scales x by 2
  mdevio::test::WriteLines(Mav0("cam0/sensor.yaml"), lines);
  const DatasetError e = ReadError();
  EXPECT_EQ(e.field(), "T_BS.data");
  EXPECT_NE(std::string(e.what()).find("not a rotation"), std::string::npos) << e.what();
}

TEST_F(EurocBadInput, MissingFiles) {
  fs::remove(Mav0("imu0/data.csv"));
  DatasetError e = ReadError();
  EXPECT_EQ(e.file(), Mav0("imu0/data.csv"));
  EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  const DatasetError e2 = CaptureError([&] { ReadEuroc((dir_.path() / "nowhere").string()); });
  EXPECT_NE(std::string(e2.what()).find("does not exist"), std::string::npos);
}

TEST_F(EurocBadInput, NonUnitGroundTruthQuaternion) {
  mdevio::test::ReplaceLine(Mav0("state_groundtruth_estimate0/data.csv"), 3,
                            std::to_string(data_.seq.ground_truth[1].t_ns) +
                                ",1,2,3,0.9,0.1,0.1,0.1,0,0,0,0,0,0,0,0,0");
  const DatasetError e = ReadError();
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "q_RS_w []");
}

TEST_F(EurocBadInput, MissingGroundTruthWhenRequired) {
  fs::remove(Mav0("state_groundtruth_estimate0/data.csv"));
  EXPECT_TRUE(ReadEuroc(dir_.str()).ground_truth.empty());
  mdevio::datasets::EurocReaderOptions opt;
  opt.require_ground_truth = true;
  const DatasetError e = CaptureError([&] { ReadEuroc(dir_.str(), opt); });
  EXPECT_EQ(e.file(), Mav0("state_groundtruth_estimate0/data.csv"));
}

}  // namespace
