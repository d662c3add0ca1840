// FileDepthProvider: the folder is indexed by the stamps in the names, frames get the map within
// the tolerance (or a counted skip / an error), every bad input names the folder or file.
#include "mdevio/depth/file_depth_provider.h"

#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

namespace mdevio::depth {
namespace {

namespace fs = std::filesystem;
constexpr int kW = 20, kH = 15;
constexpr int64_t kMs = 1'000'000;

// A fresh folder per test, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(fs::temp_directory_path() /
              ("mdevio_file_depth_" + tag + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

cv::Mat Map(float base) {
  cv::Mat m(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) m.at<float>(y, x) = base + 0.25f * x + 0.5f * y;
  return m;
}

FileDepthProviderOptions Options(const TempDir& dir) {
  FileDepthProviderOptions o;
  o.folder = dir.str();
  o.image_size = {kW, kH};
  return o;
}

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

const cv::Mat kImage(kH, kW, CV_8UC1, cv::Scalar(0));

TEST(FileDepthProvider, MatchesFramesByStampInEveryFormat) {
  TempDir dir("formats");
  datasets::WriteNpyDepth(dir.File("1000000000.npy"), Map(1.0f), datasets::NpyFloat::kFloat32);
  datasets::WriteNpyDepth(dir.File("1050000000.npy"), Map(2.0f), datasets::NpyFloat::kFloat16);
  datasets::WritePng16Depth(dir.File("1.100000000.png"), Map(3.0f), 0.001);  // seconds in name
  std::ofstream(dir.File("README.txt")) << "not a depth file";  // ignored
  FileDepthProviderOptions o = Options(dir);
  o.kind = DepthKind::kMetric;
  o.latency_s = 0.03;
  FileDepthProvider provider(o);
  ASSERT_EQ(provider.files().size(), 3u);
  EXPECT_EQ(provider.files()[2].first, 1'100'000'000);
  EXPECT_EQ(provider.name(), "files:" + fs::path(dir.str()).filename().string());
  EXPECT_DOUBLE_EQ(provider.latency_s(), 0.03);

  DepthPrediction p = provider.Predict(kImage, 1'000'000'000);
  EXPECT_EQ(p.t_ns, 1'000'000'000);
  EXPECT_EQ(p.kind, DepthKind::kMetric);
  ASSERT_EQ(p.map.type(), CV_32FC1);
  EXPECT_EQ(cv::norm(p.map, Map(1.0f), cv::NORM_INF), 0.0);  // float32: exact
  // float16 holds 11 significant bits: values up to ~13 to within 2^-7.
  p = provider.Predict(kImage, 1'050'000'000 + kMs / 2);  // half the 1 ms tolerance off
  EXPECT_LE(cv::norm(p.map, Map(2.0f), cv::NORM_INF), 1.0 / 128);
  // 16-bit PNG at 1 mm: to within half a millimetre.
  p = provider.Predict(kImage, 1'100'000'000 - kMs);  // exactly at the tolerance
  EXPECT_LE(cv::norm(p.map, Map(3.0f), cv::NORM_INF), 0.0005 + 1e-6);
  EXPECT_EQ(provider.skipped_frames(), 0);
}

TEST(FileDepthProvider, FrameWithoutMapIsASkipOrAnError) {
  TempDir dir("missing");
  datasets::WriteNpyDepth(dir.File("1000000000.npy"), Map(1.0f), datasets::NpyFloat::kFloat32);
  datasets::WriteNpyDepth(dir.File("1100000000.npy"), Map(2.0f), datasets::NpyFloat::kFloat32);
  FileDepthProviderOptions o = Options(dir);
  o.source.require_every_frame = false;
  FileDepthProvider lenient(o);
  const DepthPrediction p = lenient.Predict(kImage, 1'050'000'000);  // 50 ms from both
  EXPECT_TRUE(p.map.empty());
  EXPECT_NE(p.error.find("t_ns 1050000000"), std::string::npos) << p.error;
  EXPECT_EQ(lenient.skipped_frames(), 1);
  EXPECT_TRUE(lenient.Predict(kImage, 900'000'000).map.empty());  // before the first file
  EXPECT_TRUE(lenient.Predict(kImage, 1'200'000'000).map.empty());  // after the last
  EXPECT_EQ(lenient.skipped_frames(), 3);
  EXPECT_FALSE(lenient.Predict(kImage, 1'100'000'000).map.empty());

  o.source.require_every_frame = true;
  FileDepthProvider strict(o);
  const std::string msg = MessageOf([&] { strict.Predict(kImage, 1'050'000'000); });
  EXPECT_NE(msg.find("no depth map within 1000000 ns of frame t_ns 1050000000"),
            std::string::npos) << msg;
}

TEST(FileDepthProvider, BadFoldersAndNamesAreNamed) {
  FileDepthProviderOptions o;
  o.folder = "/nonexistent/mdevio_depth_maps";
  std::string msg = MessageOf([&] { FileDepthProvider p(o); });
  EXPECT_NE(msg.find("/nonexistent/mdevio_depth_maps"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;

  TempDir empty("empty");
  o.folder = empty.str();
  msg = MessageOf([&] { FileDepthProvider p(o); });
  EXPECT_NE(msg.find("no .npy or .png"), std::string::npos) << msg;

  TempDir unnamed("unnamed");
  datasets::WriteNpyDepth(unnamed.File("depth_final.npy"), Map(1.0f), datasets::NpyFloat::kFloat32);
  o.folder = unnamed.str();
  msg = MessageOf([&] { FileDepthProvider p(o); });
  EXPECT_NE(msg.find(unnamed.File("depth_final.npy")), std::string::npos) << msg;

  TempDir twice("twice");
  datasets::WriteNpyDepth(twice.File("1000000000.npy"), Map(1.0f), datasets::NpyFloat::kFloat32);
  datasets::WritePng16Depth(twice.File("1.000000000.png"), Map(1.0f), 0.001);
  o.folder = twice.str();
  msg = MessageOf([&] { FileDepthProvider p(o); });
  EXPECT_NE(msg.find(twice.File("1000000000.npy")), std::string::npos) << msg;
  EXPECT_NE(msg.find(twice.File("1.000000000.png")), std::string::npos) << msg;
  EXPECT_NE(msg.find("same timestamp 1000000000"), std::string::npos) << msg;
}

TEST(FileDepthProvider, CorruptOrWrongSizeFileIsNamed) {
  TempDir dir("corrupt");
  std::ofstream(dir.File("1000000000.npy"), std::ios::binary) << "\x93NUMPY garbage";
  datasets::WriteNpyDepth(dir.File("2000000000.npy"), cv::Mat(kH, kW + 5, CV_32F, cv::Scalar(1)),
                          datasets::NpyFloat::kFloat32);
  FileDepthProvider provider(Options(dir));
  std::string msg = MessageOf([&] { provider.Predict(kImage, 1'000'000'000); });
  EXPECT_NE(msg.find(dir.File("1000000000.npy")), std::string::npos) << msg;
  msg = MessageOf([&] { provider.Predict(kImage, 2'000'000'000); });
  EXPECT_NE(msg.find(dir.File("2000000000.npy")), std::string::npos) << msg;

  // Without an expected size, a map of another aspect ratio than the image is still refused.
  FileDepthProviderOptions o = Options(dir);
  o.image_size = {0, 0};
  FileDepthProvider unsized(o);
  msg = MessageOf([&] { unsized.Predict(cv::Mat(kH, kW / 2, CV_8UC1), 2'000'000'000); });
  EXPECT_NE(msg.find(dir.File("2000000000.npy")), std::string::npos) << msg;
}

TEST(FileDepthProvider, OptionsValidateNameTheField) {
  auto field_of = [](const FileDepthProviderOptions& o) { return MessageOf([&] { o.Validate(); }); };
  FileDepthProviderOptions o;
  EXPECT_NE(field_of(o).find("folder"), std::string::npos);
  o.folder = "/tmp";
  o.latency_s = -1;
  EXPECT_NE(field_of(o).find("latency_s"), std::string::npos);
  o.latency_s = 0;
  o.source.match = datasets::DepthMatch::kIndex;
  EXPECT_NE(field_of(o).find("source.match"), std::string::npos);
  o.source.match = datasets::DepthMatch::kTimestampInFileName;
  o.source.max_time_difference_ns = -1;
  EXPECT_NE(field_of(o).find("source.max_time_difference_ns"), std::string::npos);
  o.source.max_time_difference_ns = 0;
  o.source.png16_scale = 0;
  EXPECT_NE(field_of(o).find("source.png16_scale"), std::string::npos);
  o.source.png16_scale = 0.001;
  EXPECT_NO_THROW(o.Validate());
}

}  // namespace
}  // namespace mdevio::depth
