// The bad-input catalogue (docs/reliability.md): the cases that no module test already covers.
// Each test is one row of the catalogue table: a clear error naming the file and the field or
// line, or a documented skip that is counted.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/synthetic_sequence.h"
#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/backend/initializer_options.h"
#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/depth/affine_alignment.h"
#include "mdevio/frontend/depth_map.h"
#include "vio_config.h"

namespace mdevio {
namespace {

namespace fs = std::filesystem;
using datasets::DatasetError;
using datasets::ReadEuroc;
using test::CaptureError;

bool Contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

// --- Dataset readers -----------------------------------------------------------------------

class CatalogueEuroc : public ::testing::Test {
 protected:
  void SetUp() override { data_ = test::WriteSyntheticEuroc(dir_.str()); }
  std::string Mav0(const std::string& rel) const { return (dir_.path() / "mav0" / rel).string(); }
  std::string FirstImage() const {
    return Mav0("cam0/data/" + std::to_string(data_.seq.frames[0].t_ns) + ".png");
  }
  test::TempDir dir_;
  test::SyntheticEuroc data_;
};

TEST_F(CatalogueEuroc, EmptyImuFileNamesTheFile) {
  std::ofstream(Mav0("imu0/data.csv"), std::ios::trunc).close();
  const DatasetError e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.file(), Mav0("imu0/data.csv"));
}

TEST_F(CatalogueEuroc, HeaderOnlyImuFileIsAnError) {
  const auto lines = test::ReadLines(Mav0("imu0/data.csv"));
  test::WriteLines(Mav0("imu0/data.csv"), {lines.front()});
  const DatasetError e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.file(), Mav0("imu0/data.csv"));
}

TEST_F(CatalogueEuroc, TruncatedLastRowNamesItsLine) {
  // A file cut off mid-write (a crashed recorder): the last row ends inside a number.
  auto lines = test::ReadLines(Mav0("imu0/data.csv"));
  const int n = static_cast<int>(lines.size());
  lines.back() = lines.back().substr(0, lines.back().size() / 2);
  test::WriteLines(Mav0("imu0/data.csv"), lines);
  const DatasetError e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.file(), Mav0("imu0/data.csv"));
  EXPECT_EQ(e.line(), n);
}

TEST_F(CatalogueEuroc, NanInTheImuFileIsRejected) {
  test::ReplaceLine(Mav0("imu0/data.csv"), 3, "1403715273267142976,0.1,nan,0.3,1,2,3");
  const DatasetError e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "w_RS_S_y [rad s^-1]");
}

TEST_F(CatalogueEuroc, InfInTheImuFileIsRejected) {
  test::ReplaceLine(Mav0("imu0/data.csv"), 4, "1403715273272142976,0.1,0.2,0.3,inf,2,3");
  const DatasetError e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "a_RS_S_x [m s^-2]");
}

TEST_F(CatalogueEuroc, UndecodablePngNamesTheImage) {
  // A PNG signature with garbage after it: the decoder fails.
  std::ofstream(FirstImage(), std::ios::trunc | std::ios::binary)
      << std::string("\x89PNG\r\n\x1a\n", 8) << " not an image";
  DatasetError e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.file(), FirstImage());
  EXPECT_TRUE(Contains(e.what(), "cannot decode image")) << e.what();
  // Not an image format at all (here a DICOM header, whose decoder aborts on bad input): refused
  // before any decoder sees it.
  std::ofstream(FirstImage(), std::ios::trunc | std::ios::binary)
      << std::string(128, '\0') << "DICM" << std::string(64, '\x01');
  e = CaptureError([&] { ReadEuroc(dir_.str()); });
  EXPECT_EQ(e.file(), FirstImage());
  EXPECT_TRUE(Contains(e.what(), "not a PNG, JPEG, BMP, TIFF, PNM or WebP image")) << e.what();
}

TEST_F(CatalogueEuroc, SixteenBitAndColourImagesAreReadAsGrey) {
  // Documented conversion (docs/datasets.md): 16-bit grey and BGR images become 8-bit grey.
  cv::Mat grey16;
  data_.images[0].convertTo(grey16, CV_16UC1, 256.0);
  ASSERT_TRUE(cv::imwrite(FirstImage(), grey16));
  const datasets::Sequence seq = ReadEuroc(dir_.str());
  const cv::Mat back = datasets::LoadFrameImage(seq, 0);
  EXPECT_EQ(back.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(back, data_.images[0], cv::NORM_INF), 0.0);

  cv::Mat bgr;
  cv::cvtColor(data_.images[0], bgr, cv::COLOR_GRAY2BGR);
  ASSERT_TRUE(cv::imwrite(FirstImage(), bgr));
  const cv::Mat back2 = datasets::LoadFrameImage(ReadEuroc(dir_.str()), 0);
  EXPECT_EQ(back2.type(), CV_8UC1);
  EXPECT_LE(cv::norm(back2, data_.images[0], cv::NORM_INF), 1.0);
}

TEST_F(CatalogueEuroc, MissingSequenceFolderNamesIt) {
  const std::string missing = dir_.str() + "/does_not_exist";
  const DatasetError e = CaptureError([&] { ReadEuroc(missing); });
  EXPECT_TRUE(Contains(e.what(), "does_not_exist")) << e.what();
}

// --- Depth maps ------------------------------------------------------------------------------

TEST(CatalogueDepth, NpyWithNanAndInfKeepsThemAsNoValue) {
  // Non-finite pixels are "no prediction" (depth_map.h), never a crash or a number.
  test::TempDir dir;
  cv::Mat m(6, 8, CV_32FC1, cv::Scalar(2.0f));
  m.at<float>(1, 1) = std::numeric_limits<float>::quiet_NaN();
  m.at<float>(2, 2) = std::numeric_limits<float>::infinity();
  const std::string path = dir.str() + "/m.npy";
  datasets::WriteNpyDepth(path, m, datasets::NpyFloat::kFloat32);
  const cv::Mat back = datasets::ReadNpyDepth(path);
  EXPECT_TRUE(std::isnan(back.at<float>(1, 1)));
  EXPECT_FALSE(IsValidDepth(back.at<float>(1, 1)));
  EXPECT_FALSE(IsValidDepth(back.at<float>(2, 2)));
  EXPECT_TRUE(IsValidDepth(back.at<float>(0, 0)));
}

TEST(CatalogueDepth, WrongDtypeOrAspectIsAnErrorNamingTheCaller) {
  const cv::Size image(64, 48);
  try {
    CheckDepthMap(cv::Mat(48, 64, CV_8UC1, cv::Scalar(3)), image, "who");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(Contains(e.what(), "who")) << e.what();
  }
  EXPECT_THROW(CheckDepthMap(cv::Mat(48, 48, CV_32FC1, cv::Scalar(3)), image, "who"),
               std::invalid_argument);
  EXPECT_NO_THROW(CheckDepthMap(cv::Mat(24, 32, CV_32FC1, cv::Scalar(3)), image, "who"));
}

std::vector<depth::DepthCorrespondence> SceneCorrespondences(int n, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> lam(0.1, 1.0);
  std::vector<depth::DepthCorrespondence> c(n);
  for (auto& x : c) {
    x.lambda = lam(*rng);
    x.d = (x.lambda - 0.05) / 0.4;  // a network with s = 0.4, t = 0.05
  }
  return c;
}

TEST(CatalogueDepth, AllNanAllZeroAndConstantMapsAreRefused) {
  std::mt19937_64 rng(3);
  depth::AffineAlignmentOptions o;
  auto c = SceneCorrespondences(40, &rng);
  for (auto& x : c) x.d = std::nan("");
  depth::AffineFit f = depth::FitAffine(c, o, &rng);
  EXPECT_FALSE(f.ok);
  EXPECT_TRUE(Contains(f.refused, "too few correspondences")) << f.refused;
  for (auto& x : c) x.d = 0.0;  // all zero: an inverse-depth 0 is "infinitely far" everywhere
  f = depth::FitAffine(c, o, &rng);
  EXPECT_FALSE(f.ok);
  for (auto& x : c) x.d = 0.7;  // all constant
  f = depth::FitAffine(c, o, &rng);
  EXPECT_FALSE(f.ok) << "s " << f.s << " t " << f.t;
}

TEST(CatalogueDepth, MapsUnrelatedToTheSceneAreRefused) {
  // Uniform noise in place of a map (a broken network): at most a few % pass by chance
  // (one-sided p = 0.023 at min_rank_correlation_z 2), while a real map with 30 % outliers
  // passes nearly always.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> noise(0.01, 10.0);
  depth::AffineAlignmentOptions o;
  int garbage_ok = 0, real_ok = 0;
  const int trials = 400;
  for (int k = 0; k < trials; ++k) {
    auto c = SceneCorrespondences(30, &rng);
    auto g = c;
    for (auto& x : g) x.d = noise(rng);
    garbage_ok += depth::FitAffine(g, o, &rng).ok ? 1 : 0;
    for (size_t i = 0; i < c.size(); i += 3) c[i].d = noise(rng) * 0.25;  // ~33 % outliers
    real_ok += depth::FitAffine(c, o, &rng).ok ? 1 : 0;
  }
  EXPECT_LE(garbage_ok, trials * 6 / 100) << garbage_ok << " of " << trials;
  EXPECT_GE(real_ok, trials * 95 / 100) << real_ok << " of " << trials;
}

// --- IMU stream into the estimator ---------------------------------------------------------

class CatalogueImu : public ::testing::Test {
 protected:
  backend::SlidingWindowEstimator Make(double acc_range = 0, double gyr_range = 0) {
    backend::EstimatorOptions eo;
    eo.acc_range_mps2 = acc_range;
    eo.gyr_range_radps = gyr_range;
    return backend::SlidingWindowEstimator(eo, backend::InitializerOptions());
  }
  static ImuSample Sample(int64_t t_ns, double ax = 0.0) {
    ImuSample s;
    s.t_ns = t_ns;
    s.acc = Eigen::Vector3d(ax, 0, 9.81);
    s.gyr = Eigen::Vector3d(0.01, 0, 0);
    return s;
  }
};

TEST_F(CatalogueImu, NonFiniteSamplesAreDroppedAndCounted) {
  auto est = Make();
  EXPECT_TRUE(est.ProcessImu(Sample(0)));
  ImuSample bad = Sample(5'000'000);
  bad.acc.y() = std::nan("");
  EXPECT_FALSE(est.ProcessImu(bad));
  bad = Sample(6'000'000);
  bad.gyr.z() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(est.ProcessImu(bad));
  EXPECT_TRUE(est.ProcessImu(Sample(10'000'000)));
  EXPECT_EQ(est.imu_input_stats().non_finite, 2);
  EXPECT_EQ(est.imu_input_stats().accepted, 2);
}

TEST_F(CatalogueImu, DuplicatedAndEarlierStampsAreDroppedAndCounted) {
  auto est = Make();
  EXPECT_TRUE(est.ProcessImu(Sample(0)));
  EXPECT_TRUE(est.ProcessImu(Sample(5'000'000)));
  EXPECT_FALSE(est.ProcessImu(Sample(5'000'000)));  // duplicate
  EXPECT_FALSE(est.ProcessImu(Sample(1'000'000)));  // earlier
  EXPECT_TRUE(est.ProcessImu(Sample(10'000'000)));
  EXPECT_EQ(est.imu_input_stats().non_increasing, 2);
  EXPECT_EQ(est.imu_input_stats().accepted, 3);
}

TEST_F(CatalogueImu, GapsAreCountedWithTheLongest) {
  auto est = Make();  // max_imu_gap_s 0.05
  EXPECT_TRUE(est.ProcessImu(Sample(0)));
  EXPECT_TRUE(est.ProcessImu(Sample(40'000'000)));   // 40 ms: not a gap
  EXPECT_TRUE(est.ProcessImu(Sample(540'000'000)));  // 0.5 s
  EXPECT_TRUE(est.ProcessImu(Sample(640'000'000)));  // 0.1 s
  EXPECT_EQ(est.imu_input_stats().gaps, 2);
  EXPECT_NEAR(est.imu_input_stats().longest_gap_s, 0.5, 1e-12);
}

TEST_F(CatalogueImu, SaturatedReadingsAreCountedWhenTheRangeIsKnown) {
  auto est = Make(16 * 9.81, 0.0);
  EXPECT_TRUE(est.ProcessImu(Sample(0, 16 * 9.81)));  // clipped at the range: used, counted
  EXPECT_TRUE(est.ProcessImu(Sample(5'000'000, 3.0)));
  EXPECT_EQ(est.imu_input_stats().saturated, 1);
  auto unknown = Make();
  EXPECT_TRUE(unknown.ProcessImu(Sample(0, 1000.0)));
  EXPECT_EQ(unknown.imu_input_stats().saturated, 0);
}

TEST(CatalogueImuOptions, InvalidCheckValuesNameTheField) {
  backend::EstimatorOptions eo;
  eo.max_imu_gap_s = 0.0;
  try {
    eo.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(Contains(e.what(), "max_imu_gap_s")) << e.what();
  }
  eo = backend::EstimatorOptions();
  eo.acc_range_mps2 = std::nan("");
  EXPECT_THROW(eo.Validate(), std::invalid_argument);
}

// --- Configuration -------------------------------------------------------------------------

void ExpectConfigError(const std::string& text, const std::string& needle) {
  test::TempDir dir;
  const std::string path = dir.str() + "/c.yaml";
  std::ofstream(path) << text;
  try {
    vio::LoadVioConfig(path);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(Contains(e.what(), path)) << e.what();
    EXPECT_TRUE(Contains(e.what(), needle)) << e.what();
  }
}

TEST(CatalogueConfig, AMapOrListWhereANumberBelongsNamesTheKey) {
  ExpectConfigError("max_cnt: {a: 1}\n", "'max_cnt'");
  ExpectConfigError("acc_n: [0.1, 0.2]\n", "'acc_n'");
}

TEST(CatalogueConfig, OutOfRangeValuesNameTheKey) {
  ExpectConfigError("alignment_inlier_ratio: 1.5\n", "alignment_inlier_ratio");
  ExpectConfigError("max_imu_gap_s: 0\n", "'max_imu_gap_s'");
  ExpectConfigError("imu_acc_range: -1\n", "'imu_acc_range'");
  ExpectConfigError("freq: -10\n", "'freq'");
}

TEST(CatalogueConfig, AnEmptyOrBinaryFileIsHandled) {
  test::TempDir dir;
  const std::string bin = dir.str() + "/b.yaml";
  std::ofstream(bin, std::ios::binary) << std::string("\x00\x01\x02\xff\xfe", 5);
  try {
    vio::LoadVioConfig(bin);
    ADD_FAILURE() << "binary file accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(Contains(e.what(), bin)) << e.what();
  }
}

}  // namespace
}  // namespace mdevio
