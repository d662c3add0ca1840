// The dataset readers' fuzz harnesses (fuzz_harness.h): text tables and the EuRoC csv files,
// .npy, EuRoC sensor.yaml, depth PNGs.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "fuzz_harness.h"
#include "fuzz_scratch.h"
#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/euroc_sensor_yaml.h"
#include "mdevio/datasets/npy.h"
#include "mdevio/datasets/text_table.h"

namespace fs = std::filesystem;

namespace mdevio::fuzz {
namespace {

using datasets::DatasetError;

// --- text tables ---

bool IsTrimmed(const std::string& s) {
  const std::string ws = " \t\r\n";
  return s.empty() || (ws.find(s.front()) == std::string::npos &&
                       ws.find(s.back()) == std::string::npos);
}

void CheckTable(const datasets::TextTable& t, datasets::Separator sep, std::size_t input_lines) {
  Require(t.rows.size() + t.comment_lines.size() <= input_lines,
          "more rows and comments than lines in the input");
  int previous_line = 0;
  for (const datasets::TextRow& row : t.rows) {
    Require(row.line > previous_line, "row line numbers do not increase");
    previous_line = row.line;
    Require(!row.fields.empty(), "a non-blank row without fields");
    for (const std::string& f : row.fields) {
      Require(IsTrimmed(f), "field '" + f + "' is not trimmed");
      if (sep == datasets::Separator::kWhitespace)
        Require(!f.empty() && f.find_first_of(" \t\r\n") == std::string::npos,
                "whitespace field '" + f + "' is empty or holds whitespace");
    }
  }
}

// Every field through the strict number parsers: an integer is also the number it denotes.
void ParseFields(const datasets::TextTable& t) {
  for (const datasets::TextRow& row : t.rows) {
    for (const std::string& f : row.fields) {
      bool is_int = false;
      int64_t i = 0;
      try {
        i = datasets::ParseInt64(f, t.path, row.line, "f");
        is_int = true;
      } catch (const DatasetError&) {
      }
      try {
        const double d = datasets::ParseDouble(f, t.path, row.line, "f");
        Require(std::isfinite(d), "ParseDouble returned a non-finite value for '" + f + "'");
        if (is_int)
          Require(d == static_cast<double>(i), "ParseDouble and ParseInt64 disagree on '" + f + "'");
      } catch (const DatasetError&) {
        Require(!is_int, "'" + f + "' is an integer but not a number");
      }
    }
  }
  // Named columns: as many as the first row has, parsed as integers (timestamps) that increase.
  if (t.rows.empty()) return;
  std::vector<std::string> columns;
  for (std::size_t c = 0; c < t.rows.front().fields.size(); ++c)
    columns.push_back("c" + std::to_string(c));
  bool has_previous = false;
  int64_t previous = 0;
  for (const datasets::TextRow& row : t.rows) {
    try {
      const datasets::RowParser p(t, row, columns);
      const int64_t stamp = p.Int64(0);
      datasets::CheckIncreasing(previous, stamp, has_previous, t.path, row.line, columns[0]);
      Require(!has_previous || stamp > previous, "CheckIncreasing let a step back through");
      for (std::size_t c = 1; c < columns.size(); ++c) {
        p.Double(c);
        Require(!p.Text(c).empty(), "RowParser::Text returned an empty field");
      }
      previous = stamp;
      has_previous = true;
    } catch (const DatasetError&) {
    }
  }
}

// A small valid EuRoC folder (one 4x3 frame); fuzz inputs replace one of its csv files.
struct EurocFolder {
  std::string root, cam_csv, imu_csv, gt_dir, gt_csv;
  std::string cam_default, imu_default;
};

const EurocFolder& Euroc() {
  static const EurocFolder folder = [] {
    EurocFolder f;
    f.root = ScratchPath("euroc");
    const fs::path mav0 = fs::path(f.root) / "mav0";
    fs::create_directories(mav0 / "cam0" / "data");
    fs::create_directories(mav0 / "imu0");
    datasets::CameraCalibration cam;
    cam.width = 4;
    cam.height = 3;
    cam.fx = cam.fy = 2.0;
    cam.cx = 2.0;
    cam.cy = 1.5;
    cam.distortion = {0, 0, 0, 0};
    cam.rate_hz = 20;
    datasets::WriteEurocCameraYaml((mav0 / "cam0" / "sensor.yaml").string(), cam);
    datasets::ImuCalibration imu;
    imu.rate_hz = 200;
    imu.acc_n = imu.gyr_n = imu.acc_w = imu.gyr_w = 1e-3;
    datasets::WriteEurocImuYaml((mav0 / "imu0" / "sensor.yaml").string(), imu);
    if (!cv::imwrite((mav0 / "cam0" / "data" / "1000.png").string(),
                     cv::Mat(3, 4, CV_8UC1, cv::Scalar(7))))
      throw std::runtime_error("fuzz harness: cannot write the EuRoC image");
    f.cam_csv = (mav0 / "cam0" / "data.csv").string();
    f.imu_csv = (mav0 / "imu0" / "data.csv").string();
    f.gt_dir = (mav0 / "state_groundtruth_estimate0").string();
    f.gt_csv = f.gt_dir + "/data.csv";
    f.cam_default = "#timestamp [ns],filename\n1000,1000.png\n";
    f.imu_default = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n1000,0,0,0,0,0,9.8\n2000,0,0,0,0,0,9.8\n";
    return f;
  }();
  return folder;
}

bool FuzzEurocCsv(int which, const uint8_t* data, size_t size) {
  const EurocFolder& f = Euroc();
  WriteBytes(f.cam_csv, f.cam_default.data(), f.cam_default.size());
  WriteBytes(f.imu_csv, f.imu_default.data(), f.imu_default.size());
  std::error_code ec;
  fs::remove_all(f.gt_dir, ec);
  if (which == 2) WriteBytes(f.imu_csv, data, size);
  if (which == 3) WriteBytes(f.cam_csv, data, size);
  if (which == 4) {
    fs::create_directories(f.gt_dir);
    WriteBytes(f.gt_csv, data, size);
  }
  datasets::Sequence seq;
  try {
    seq = datasets::ReadEuroc(f.root);
  } catch (const DatasetError&) {
    return false;
  }
  Require(!seq.frames.empty() && !seq.imu_records.empty(), "ReadEuroc returned no frames or IMU");
  for (std::size_t i = 1; i < seq.frames.size(); ++i)
    Require(seq.frames[i].t_ns > seq.frames[i - 1].t_ns, "frame timestamps do not increase");
  for (std::size_t i = 1; i < seq.imu_records.size(); ++i)
    Require(seq.imu_records[i].t_ns > seq.imu_records[i - 1].t_ns, "IMU stamps do not increase");
  for (const datasets::GroundTruthRecord& g : seq.ground_truth) {
    Require(std::abs(g.q_w_b.norm() - 1.0) < 1e-9, "ground-truth quaternion is not unit");
    Require(g.p_w_b.allFinite() && g.v_w.allFinite(), "ground truth is not finite");
  }
  return true;
}

}  // namespace

bool FuzzCsvTable(const uint8_t* data, size_t size) {
  int which = 0;
  if (size > 0 && data[0] >= '0' && data[0] <= '4') {
    which = data[0] - '0';
    ++data;
    --size;
  }
  if (which >= 2) return FuzzEurocCsv(which, data, size);
  const std::string path = ScratchPath("table.csv");
  WriteBytes(path, data, size);
  std::size_t lines = 1;
  for (size_t i = 0; i < size; ++i) lines += data[i] == '\n';
  const datasets::Separator sep =
      which == 1 ? datasets::Separator::kWhitespace : datasets::Separator::kComma;
  datasets::TextTable t;
  try {
    t = datasets::ReadTextTable(path, sep);
  } catch (const DatasetError&) {
    return false;
  }
  CheckTable(t, sep, lines);
  ParseFields(t);
  return true;
}

// --- .npy ---

bool FuzzNpy(const uint8_t* data, size_t size) {
  const std::string path = ScratchPath("in.npy");
  WriteBytes(path, data, size);
  datasets::NpyArray a;
  try {
    a = datasets::ReadNpy(path);
  } catch (const DatasetError&) {
    return false;
  }
  Require(a.data.size() == a.size() * datasets::NpyArray::ItemSize(a.dtype),
          "data bytes do not match shape and dtype");
  Require(datasets::NpyToDoubles(a).size() == a.size(), "NpyToDoubles lost elements");
  const std::string copy = ScratchPath("copy.npy");
  datasets::WriteNpy(copy, a);
  const datasets::NpyArray b = datasets::ReadNpy(copy);
  Require(b.dtype == a.dtype && b.shape == a.shape && b.data == a.data,
          "WriteNpy + ReadNpy is not the identity");
  try {
    const cv::Mat m = datasets::ReadNpyDepth(path);
    Require(m.type() == CV_32FC1 && a.shape.size() == 2 &&
                static_cast<std::size_t>(m.rows) == a.shape[0] &&
                static_cast<std::size_t>(m.cols) == a.shape[1],
            "ReadNpyDepth returned a map of another size or type");
  } catch (const DatasetError&) {
  }
  return true;
}

// --- EuRoC sensor.yaml ---

bool FuzzEurocSensorYaml(const uint8_t* data, size_t size) {
  const std::string path = ScratchPath("sensor.yaml");
  const std::string copy = ScratchPath("sensor_copy.yaml");
  WriteBytes(path, data, size);
  bool accepted = false;
  try {
    const datasets::CameraCalibration c = datasets::ReadEurocCameraYaml(path);
    Require(c.width > 0 && c.height > 0 && c.fx > 0 && c.fy > 0 && c.distortion.size() == 4,
            "camera calibration out of its documented range");
    Require(c.distortion_model == "radtan" || c.distortion_model == "equidistant",
            "unexpected distortion model " + c.distortion_model);
    datasets::WriteEurocCameraYaml(copy, c);
    const datasets::CameraCalibration d = datasets::ReadEurocCameraYaml(copy);
    Require(d.width == c.width && d.height == c.height && d.fx == c.fx && d.fy == c.fy &&
                d.cx == c.cx && d.cy == c.cy && d.distortion == c.distortion &&
                d.distortion_model == c.distortion_model && d.rate_hz == c.rate_hz &&
                d.T_b_c.matrix() == c.T_b_c.matrix(),
            "camera yaml write + read is not the identity");
    accepted = true;
  } catch (const DatasetError&) {
  }
  try {
    const datasets::ImuCalibration i = datasets::ReadEurocImuYaml(path);
    datasets::WriteEurocImuYaml(copy, i);
    const datasets::ImuCalibration j = datasets::ReadEurocImuYaml(copy);
    Require(j.acc_n == i.acc_n && j.gyr_n == i.gyr_n && j.acc_w == i.acc_w &&
                j.gyr_w == i.gyr_w && j.rate_hz == i.rate_hz &&
                j.T_b_i.matrix() == i.T_b_i.matrix(),
            "IMU yaml write + read is not the identity");
    accepted = true;
  } catch (const DatasetError&) {
  }
  return accepted;
}

// --- depth PNGs ---

bool FuzzPngDepth(const uint8_t* data, size_t size) {
  // OpenCV allocates what a PNG header claims (up to 2^30 pixels by default); keep fuzz inputs
  // within the fuzzer's memory limit. Read by OpenCV at its first decode.
  static const bool limited = setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "4194304", 0) == 0;
  (void)limited;
  const std::string path = ScratchPath("depth.png");
  WriteBytes(path, data, size);
  bool accepted = false;
  try {
    const cv::Mat m = datasets::ReadDepthMap(path, datasets::DepthSourceConfig{});
    Require(!m.empty() && m.type() == CV_32FC1, "ReadDepthMap returned no CV_32FC1 map");
    accepted = true;
  } catch (const DatasetError&) {
  }
  try {
    const cv::Mat m = datasets::ReadPng16Depth(path, 0.001);
    double lo = 0, hi = 0;
    cv::minMaxLoc(m, &lo, &hi);
    Require(m.type() == CV_32FC1 && lo >= 0 && hi <= 65535 * 0.001 * (1 + 1e-6),
            "ReadPng16Depth values outside [0, 65535 * scale]");
    accepted = true;
  } catch (const DatasetError&) {
  }
  return accepted;
}

}  // namespace mdevio::fuzz
