// Depth maps on disk: .npy float32/float16, 16-bit PNG with a scale, TartanGround's float32-bytes
// PNG; round trips, agreement with numpy's own files, strict rejection of other .npy kinds, and
// matching maps to frames by timestamp or index.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/npy.h"

namespace fs = std::filesystem;
namespace ds = mdevio::datasets;
using mdevio::test::CaptureError;

namespace {

cv::Mat RandomDepth(int rows, int cols, double lo, double hi, unsigned seed) {
  cv::Mat d(rows, cols, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(d, cv::RNG::UNIFORM, lo, hi);
  return d;
}

double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

// A .npy file with a header of our choosing (padded as numpy does) and `data_bytes` of zeros.
void WriteRawNpy(const std::string& path, const std::string& dict, std::size_t data_bytes,
                 unsigned char major = 1) {
  std::string header = dict;
  const std::size_t prefix = major == 1 ? 10 : 12;
  header.append((64 - (prefix + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY", 6);
  out.put(static_cast<char>(major));
  out.put(0);
  const std::size_t n = header.size();
  out.put(static_cast<char>(n & 0xff));
  out.put(static_cast<char>((n >> 8) & 0xff));
  if (major != 1) {
    out.put(0);
    out.put(0);
  }
  out << header << std::string(data_bytes, '\0');
}

TEST(DepthMapIo, NpyFloat32RoundTripIsExact) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "d.npy").string();
  const cv::Mat d = RandomDepth(37, 53, 0.1, 100.0, 1);
  ds::WriteNpyDepth(p, d, ds::NpyFloat::kFloat32);
  const cv::Mat r = ds::ReadNpyDepth(p);
  ASSERT_EQ(r.type(), CV_32FC1);
  ASSERT_EQ(r.size(), d.size());
  EXPECT_EQ(MaxAbsDiff(r, d), 0.0);
  EXPECT_EQ(fs::file_size(p) % 64, (37u * 53u * 4u) % 64);  // header padded to 64 bytes
}

TEST(DepthMapIo, NpyFloat16RoundTripWithinHalfPrecision) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "h.npy").string();
  const cv::Mat d = RandomDepth(20, 30, 0.5, 60.0, 2);
  ds::WriteNpyDepth(p, d, ds::NpyFloat::kFloat16);
  const cv::Mat r = ds::ReadNpyDepth(p);
  EXPECT_EQ(fs::file_size(p), 128u + 20u * 30u * 2u);
  // float16 has an 11-bit significand: relative rounding error <= 2^-11.
  for (int i = 0; i < d.rows; ++i)
    for (int j = 0; j < d.cols; ++j)
      ASSERT_LE(std::abs(r.at<float>(i, j) - d.at<float>(i, j)),
                std::ldexp(1.0, -11) * d.at<float>(i, j))
          << i << "," << j;
  // Values that float16 represents exactly come back exactly.
  cv::Mat exact(2, 3, CV_32FC1);
  const float v[] = {0.5f, 1.25f, 2.0f, 1024.0f, 0.0f, 65504.0f};
  std::memcpy(exact.data, v, sizeof(v));
  ds::WriteNpyDepth(p, exact, ds::NpyFloat::kFloat16);
  EXPECT_EQ(MaxAbsDiff(ds::ReadNpyDepth(p), exact), 0.0);
}

TEST(DepthMapIo, NpyHeaderMatchesNumpysOwnFile) {
  const std::string real = std::string(MDEVIO_SHARED_DATA) +
                           "/tartanair_fragment/depth_left/000000_left_depth.npy";
  if (!fs::is_regular_file(real)) GTEST_SKIP() << "reference data absent: " << real;
  // A file written by numpy: read it, write it back, and compare the bytes.
  const cv::Mat d = ds::ReadNpyDepth(real);
  EXPECT_EQ(d.rows, 480);
  EXPECT_EQ(d.cols, 640);
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "copy.npy").string();
  ds::WriteNpyDepth(p, d, ds::NpyFloat::kFloat32);
  std::ifstream a(real, std::ios::binary), b(p, std::ios::binary);
  const std::string bytes_a((std::istreambuf_iterator<char>(a)), {});
  const std::string bytes_b((std::istreambuf_iterator<char>(b)), {});
  EXPECT_TRUE(bytes_a == bytes_b) << "header or data differ from numpy's";
}

TEST(DepthMapIo, NpyOfOtherKindsIsRejected) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "bad.npy").string();
  struct Case {
    std::string dict;
    std::size_t bytes;
    const char* field;
    const char* message;
  };
  const Case cases[] = {
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (4, 5), }", 160, "descr",
       "float32 ('<f4') or float16"},
      {"{'descr': '>f4', 'fortran_order': False, 'shape': (4, 5), }", 80, "descr",
       "unsupported dtype '>f4'"},
      {"{'descr': '|u1', 'fortran_order': False, 'shape': (4, 5), }", 20, "descr",
       "unsupported dtype '|u1'"},
      {"{'descr': '<f4', 'fortran_order': True, 'shape': (4, 5), }", 80, "fortran_order",
       "Fortran-order"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2, 4, 5), }", 160, "shape",
       "2-D (H, W), got (2, 4, 5)"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (20,), }", 80, "shape",
       "2-D (H, W), got (20)"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (4, 5), }", 79, "data", "truncated"},
      {"{'descr': '<f4', 'shape': (4, 5), }", 80, "fortran_order", "missing"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (4, x), }", 80, "shape", "malformed"},
  };
  for (const Case& c : cases) {
    WriteRawNpy(p, c.dict, c.bytes);
    const ds::DatasetError e = CaptureError([&] { ds::ReadNpyDepth(p); });
    EXPECT_EQ(e.file(), p);
    EXPECT_EQ(e.field(), c.field) << c.dict;
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
  }
  // Version 2.0 headers (4-byte length) are read.
  WriteRawNpy(p, "{'descr': '<f4', 'fortran_order': False, 'shape': (4, 5), }", 80, 2);
  EXPECT_EQ(ds::ReadNpyDepth(p).cols, 5);
  std::ofstream(p) << "not numpy at all";
  EXPECT_EQ(CaptureError([&] { ds::ReadNpyDepth(p); }).field(), "magic");
}

// Found by fuzz_npy (tests/fuzz/regressions/npy/): a dimension beyond uint64 escaped as
// std::out_of_range, and a shape whose element count wraps around size_t passed the size check
// (read as a 1x4 map, or as an empty one with a null memcpy).
TEST(DepthMapIo, NpyShapesBeyondSizeTAreRejected) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "huge.npy").string();
  struct Case {
    const char* shape;
    std::size_t bytes;
    const char* message;
  };
  const Case cases[] = {
      {"(99999999999999999999999, 2)", 16, "dimension '99999999999999999999999' out of range"},
      {"(4611686018427387904, 4)", 0, "is too large"},   // 2^62 * 4 elements: wraps to 0
      {"(4611686018427387905, 4)", 16, "is too large"},  // wraps to 4 elements
      {"(2, 2305843009213693952)", 16, "is too large"},  // 2^61 * 2 * 4 bytes: wraps to 0
  };
  for (const Case& c : cases) {
    WriteRawNpy(p, std::string("{'descr': '<f4', 'fortran_order': False, 'shape': ") + c.shape +
                       ", }",
                c.bytes);
    const ds::DatasetError e = CaptureError([&] { ds::ReadNpy(p); });
    EXPECT_EQ(e.field(), "shape") << c.shape;
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    EXPECT_EQ(CaptureError([&] { ds::ReadNpyDepth(p); }).field(), "shape") << c.shape;
  }
  // A zero dimension makes the array empty whatever the others are.
  WriteRawNpy(p, "{'descr': '<f4', 'fortran_order': False, "
                 "'shape': (4611686018427387904, 0, 4611686018427387904), }", 0);
  const ds::NpyArray empty = ds::ReadNpy(p);
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_TRUE(empty.data.empty());
}

TEST(DepthMapIo, Png16RoundTripWithinHalfAStep) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "d.png").string();
  cv::Mat d = RandomDepth(30, 40, 0.2, 60.0, 3);
  d.at<float>(0, 0) = 0.0f;                                       // no value
  d.at<float>(0, 1) = -1.0f;                                      // no value
  d.at<float>(0, 2) = std::numeric_limits<float>::quiet_NaN();    // no value
  const double scale = 0.001;                                     // millimetres
  ds::WritePng16Depth(p, d, scale);
  const cv::Mat raw = cv::imread(p, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_16UC1);
  const cv::Mat r = ds::ReadPng16Depth(p, scale);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(r.at<float>(0, j), 0.0f);
  double worst = 0;
  for (int i = 0; i < d.rows; ++i)
    for (int j = (i == 0 ? 3 : 0); j < d.cols; ++j)
      worst = std::max(worst, double(std::abs(r.at<float>(i, j) - d.at<float>(i, j))));
  EXPECT_LE(worst, 0.5 * scale + 1e-6);  // rounding to the step, plus float32 of the product
  // Through the generic reader, with the scale from the config.
  ds::DepthSourceConfig cfg;
  cfg.png16_scale = scale;
  EXPECT_EQ(MaxAbsDiff(ds::ReadDepthMap(p, cfg, 40, 30), r), 0.0);
  // Out of range is an error, not a clamp; an 8-bit PNG is not a depth map.
  EXPECT_NE(std::string(CaptureError([&] { ds::WritePng16Depth(p, d, 1e-4); }).what())
                .find("16-bit range"),
            std::string::npos);
  cv::imwrite(p, cv::Mat(5, 5, CV_8UC1, cv::Scalar(3)));
  EXPECT_NE(std::string(CaptureError([&] { ds::ReadPng16Depth(p, scale); }).what())
                .find("16-bit"),
            std::string::npos);
}

TEST(DepthMapIo, PngFloat32BytesRoundTripAndByteLayout) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "000000_lcam_front_depth.png").string();
  cv::Mat d = RandomDepth(16, 24, 0.1, 1000.0, 4);
  d.at<float>(0, 0) = 1.0f;  // 0x3F800000
  ds::WritePngFloat32BytesDepth(p, d);
  const cv::Mat rgba = cv::imread(p, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(rgba.type(), CV_8UC4);
  // Little-endian float32 bytes in OpenCV's channel order, as TartanAir's cv2-based tools expect.
  const cv::Vec4b px = rgba.at<cv::Vec4b>(0, 0);
  EXPECT_EQ(px[0], 0x00);
  EXPECT_EQ(px[1], 0x00);
  EXPECT_EQ(px[2], 0x80);
  EXPECT_EQ(px[3], 0x3F);
  EXPECT_EQ(MaxAbsDiff(ds::ReadPngFloat32BytesDepth(p), d), 0.0);
  // The generic reader tells the two PNG kinds apart by pixel type.
  EXPECT_EQ(MaxAbsDiff(ds::ReadDepthMap(p, ds::DepthSourceConfig{}), d), 0.0);
  const ds::DatasetError e =
      CaptureError([&] { ds::ReadDepthMap(p, ds::DepthSourceConfig{}, 640, 640); });
  EXPECT_NE(std::string(e.what()).find("24x16, expected 640x640"), std::string::npos);
}

// Found by fuzz_png_depth (tests/fuzz/regressions/png_depth/): an image whose header is beyond
// OpenCV's size limits made cv::imread throw cv::Exception through every image reader.
TEST(DepthMapIo, ImageBeyondOpenCvLimitsIsADatasetError) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "huge.png").string();
  std::ofstream(p, std::ios::binary) << "P5\n299999999 2\n255\n" << std::string(8, '\1');
  for (const auto& read : std::vector<std::function<void()>>{
           [&] { ds::ReadPng16Depth(p, 0.001); },
           [&] { ds::ReadDepthMap(p, ds::DepthSourceConfig{}); }}) {
    const ds::DatasetError e = CaptureError(read);
    EXPECT_EQ(e.file(), p);
    EXPECT_NE(std::string(e.what()).find("cannot decode image"), std::string::npos) << e.what();
  }
}

TEST(DepthMapIo, TimestampFromFileName) {
  EXPECT_EQ(ds::TimestampFromFileName("/a/1403715273262142976.png"), 1403715273262142976);
  EXPECT_EQ(ds::TimestampFromFileName("1403715273.262143.npy"), 1403715273262143000);
  EXPECT_EQ(ds::TimestampFromFileName("12.5_depth.npy"), 12'500'000'000);
  EXPECT_EQ(ds::TimestampFromFileName("123.png"), 123);
  EXPECT_EQ(CaptureError([] { ds::TimestampFromFileName("depth_12.npy"); }).field(), "file name");
  EXPECT_EQ(CaptureError([] { ds::TimestampFromFileName("1.1234567891.npy"); }).field(),
            "file name");
}

ds::Sequence FramesAt(const std::string& root, const std::vector<int64_t>& t) {
  ds::Sequence s;
  s.root = root;
  s.camera.width = 8;
  s.camera.height = 6;
  for (int64_t x : t) {
    ds::FrameRecord f;
    f.t_ns = x;
    s.frames.push_back(f);
  }
  return s;
}

TEST(DepthMapIo, AttachByTimestampInFileName) {
  mdevio::test::TempDir dir;
  fs::create_directories(dir.path() / "depth");
  const cv::Mat d = RandomDepth(6, 8, 1, 2, 5);
  // Frames at 1.00 s, 1.05 s, 1.10 s; files named in seconds with microseconds (off by < 1 us).
  ds::Sequence seq = FramesAt(dir.str(), {1'000'000'000, 1'050'000'000, 1'100'000'000});
  for (const char* n : {"1.000000.npy", "1.050000.npy", "1.100000.npy"})
    ds::WriteNpyDepth((dir.path() / "depth" / n).string(), d, ds::NpyFloat::kFloat32);
  std::ofstream(dir.path() / "depth" / "README.txt") << "ignored: not a depth file";
  ds::DepthSourceConfig cfg;
  cfg.folder = "depth";  // relative to seq.root
  ds::AttachDepthMaps(seq, cfg);
  EXPECT_EQ(fs::path(seq.frames[1].depth_path).filename(), "1.050000.npy");
  EXPECT_EQ(MaxAbsDiff(ds::LoadFrameDepth(seq, 2, cfg), d), 0.0);

  // A frame without a map within the tolerance is an error unless allowed.
  ds::Sequence more = FramesAt(dir.str(), {1'000'000'000, 1'050'000'000, 1'100'000'000,
                                           1'150'000'000});
  ds::DatasetError e = CaptureError([&] { ds::AttachDepthMaps(more, cfg); });
  EXPECT_NE(std::string(e.what()).find("frame t_ns 1150000000"), std::string::npos) << e.what();
  cfg.require_every_frame = false;
  ds::AttachDepthMaps(more, cfg);
  EXPECT_TRUE(more.frames[3].depth_path.empty());
  e = CaptureError([&] { ds::LoadFrameDepth(more, 3, cfg); });
  EXPECT_NE(std::string(e.what()).find("has no depth map"), std::string::npos);

  // Two files for one frame.
  ds::WriteNpyDepth((dir.path() / "depth" / "1.0500001.npy").string(), d, ds::NpyFloat::kFloat32);
  e = CaptureError([&] { ds::AttachDepthMaps(seq, cfg); });
  EXPECT_NE(std::string(e.what()).find("matches the same frame"), std::string::npos);
  // A folder that does not exist.
  cfg.folder = "nowhere";
  e = CaptureError([&] { ds::AttachDepthMaps(seq, cfg); });
  EXPECT_NE(std::string(e.what()).find("depth folder does not exist"), std::string::npos);
}

TEST(DepthMapIo, AttachByIndexInNumericOrder) {
  mdevio::test::TempDir dir;
  ds::Sequence seq = FramesAt(dir.str(), {10, 20, 30});
  cv::Mat d[3];
  const char* names[] = {"9_depth.png", "10_depth.png", "100_depth.png"};  // not lexicographic
  for (int i = 0; i < 3; ++i) {
    d[i] = cv::Mat(6, 8, CV_32FC1, cv::Scalar(1.0 + i));
    ds::WritePng16Depth((dir.path() / names[i]).string(), d[i], 0.001);
  }
  ds::DepthSourceConfig cfg;
  cfg.folder = dir.str();
  cfg.match = ds::DepthMatch::kIndex;
  cfg.kind = ds::DepthKind::kRelativeInverseDepth;
  ds::AttachDepthMaps(seq, cfg);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(fs::path(seq.frames[i].depth_path).filename(), names[i]);
    EXPECT_NEAR(ds::LoadFrameDepth(seq, i, cfg).at<float>(2, 3), 1.0 + i, 1e-6);
  }
  ds::Sequence two = FramesAt(dir.str(), {10, 20});
  const ds::DatasetError e = CaptureError([&] { ds::AttachDepthMaps(two, cfg); });
  EXPECT_NE(std::string(e.what()).find("3 depth files for 2 frames"), std::string::npos);
}

}  // namespace
