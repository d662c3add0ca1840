#include "mdevio/datasets/euroc_writer.h"

#include <cctype>
#include <charconv>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/euroc_sensor_yaml.h"
#include "mdevio/datasets/image_io.h"

namespace fs = std::filesystem;

namespace mdevio::datasets {
namespace {

const char kFrameHeader[] = "#timestamp [ns],filename";
const char kImuHeader[] =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
const char kGroundTruthHeader[] =
    "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
    "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
    "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
    "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]";

// Shortest text that parses back to the same double.
void Put(std::ostream& out, double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out.write(buf, res.ptr - buf);
}

void PutVec(std::ostream& out, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) {
    out << ',';
    Put(out, v[i]);
  }
}

void MakeDirs(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw DatasetError(p.string(), 0, "", "cannot create folder: " + ec.message());
}

void CheckFolderName(const std::string& folder) {
  if (folder.empty() || folder.find('/') != std::string::npos || folder == "." || folder == "..")
    throw DatasetError(folder, 0, "folder", "extra folder must be a plain folder name");
}

void CopyFile(const std::string& from, const fs::path& to) {
  std::error_code ec;
  if (!fs::is_regular_file(from, ec)) throw DatasetError(from, 0, "", "file does not exist");
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw DatasetError(to.string(), 0, "", "cannot copy " + from + ": " + ec.message());
}

}  // namespace

EurocWriter::EurocWriter(const std::string& root, const CameraCalibration& camera,
                         const ImuCalibration& imu, const EurocWriterOptions& options)
    : options_(options), camera_(camera) {
  if (camera.width <= 0 || camera.height <= 0)
    throw DatasetError(root, 0, "camera.width/height", "camera size must be positive");
  const fs::path mav0 = fs::path(root) / "mav0";
  std::error_code ec;
  if (fs::exists(mav0, ec) && !options.overwrite)
    throw DatasetError(mav0.string(), 0, "",
                       "already exists; set EurocWriterOptions::overwrite to write into it");
  mav0_ = mav0.string();
  MakeDirs(mav0 / options.camera_folder / "data");
  MakeDirs(mav0 / options.imu_folder);
  WriteEurocCameraYaml((mav0 / options.camera_folder / "sensor.yaml").string(), camera,
                       options.camera_comment);
  WriteEurocImuYaml((mav0 / options.imu_folder / "sensor.yaml").string(), imu,
                    options.imu_comment);
  {
    std::ofstream body((mav0 / "body.yaml").string());
    body << "%YAML:1.0\ncomment: MDE-VIO body frame (the IMU frame when imu0 T_BS is identity)\n";
  }
  OpenStream("frames", options.camera_folder, kFrameHeader);
  OpenStream("imu", options.imu_folder, kImuHeader);
}

EurocWriter::~EurocWriter() {
  try {
    Close();
  } catch (...) {
    // Destructors must not throw; call Close() to see write errors.
  }
}

EurocWriter::Stream& EurocWriter::OpenStream(const std::string& key, const std::string& folder,
                                             const std::string& header) {
  auto it = streams_.find(key);
  if (it != streams_.end()) return *it->second;
  if (closed_) throw DatasetError(mav0_, 0, "", "writer is closed");
  auto s = std::make_unique<Stream>();
  MakeDirs(fs::path(mav0_) / folder);
  s->path = (fs::path(mav0_) / folder / "data.csv").string();
  s->out.open(s->path);
  if (!s->out) throw DatasetError(s->path, 0, "", "cannot create file");
  s->out << header << '\n';
  return *(streams_[key] = std::move(s));
}

EurocWriter::Stream& EurocWriter::ExtraStream(const std::string& folder) {
  CheckFolderName(folder);
  if (folder == options_.camera_folder || folder == options_.imu_folder ||
      folder == options_.ground_truth_folder)
    throw DatasetError(folder, 0, "folder", "extra folder name clashes with a sensor folder");
  MakeDirs(fs::path(mav0_) / folder / "data");
  return OpenStream("extra:" + folder, folder, kFrameHeader);
}

void EurocWriter::CheckTime(Stream& s, int64_t t_ns) {
  if (s.has_last && t_ns <= s.last_t_ns)
    throw DatasetError(s.path, 0, "timestamp [ns]",
                       "timestamp " + std::to_string(t_ns) + " does not increase (previous " +
                           std::to_string(s.last_t_ns) + ")");
  s.last_t_ns = t_ns;
  s.has_last = true;
}

std::string EurocWriter::AddFrame(int64_t t_ns, const cv::Mat& image) {
  Stream& s = OpenStream("frames", options_.camera_folder, kFrameHeader);
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw DatasetError(s.path, 0, "image", "frame must be 8-bit with 1 or 3 channels");
  if (image.cols != camera_.width || image.rows != camera_.height)
    throw DatasetError(s.path, 0, "image",
                       "frame is " + std::to_string(image.cols) + "x" +
                           std::to_string(image.rows) + ", calibration says " +
                           std::to_string(camera_.width) + "x" + std::to_string(camera_.height));
  CheckTime(s, t_ns);
  const std::string name = std::to_string(t_ns) + ".png";
  const fs::path path = fs::path(mav0_) / options_.camera_folder / "data" / name;
  if (!cv::imwrite(path.string(), image))
    throw DatasetError(path.string(), 0, "", "cannot write PNG");
  s.out << t_ns << ',' << name << '\n';
  return path.string();
}

std::string EurocWriter::AddFrameFromFile(int64_t t_ns, const std::string& image_path) {
  Stream& s = OpenStream("frames", options_.camera_folder, kFrameHeader);
  const std::string name = std::to_string(t_ns) + ".png";
  const fs::path path = fs::path(mav0_) / options_.camera_folder / "data" / name;
  std::string ext = fs::path(image_path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".png") return AddFrame(t_ns, LoadImage(image_path, camera_.width, camera_.height,
                                                     ImageColor::kUnchanged));
  LoadImage(image_path, camera_.width, camera_.height, ImageColor::kUnchanged);  // size check
  CheckTime(s, t_ns);
  CopyFile(image_path, path);
  s.out << t_ns << ',' << name << '\n';
  return path.string();
}

void EurocWriter::AddImu(const ImuRecord& r) {
  Stream& s = OpenStream("imu", options_.imu_folder, kImuHeader);
  CheckTime(s, r.t_ns);
  s.out << r.t_ns;
  PutVec(s.out, r.gyr);
  PutVec(s.out, r.acc);
  s.out << '\n';
}

void EurocWriter::AddGroundTruth(const GroundTruthRecord& g) {
  const bool first = streams_.find("gt") == streams_.end();
  Stream& s = OpenStream("gt", options_.ground_truth_folder, kGroundTruthHeader);
  if (first) {
    std::ofstream yaml((fs::path(mav0_) / options_.ground_truth_folder / "sensor.yaml").string());
    yaml << "%YAML:1.0\nsensor_type: visual-inertial\ncomment: ground truth of the body frame\n\n"
         << "T_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.0,\n"
         << "         0.0, 1.0, 0.0, 0.0,\n         0.0, 0.0, 1.0, 0.0,\n"
         << "         0.0, 0.0, 0.0, 1.0]\n";
  }
  CheckTime(s, g.t_ns);
  s.out << g.t_ns;
  PutVec(s.out, g.p_w_b);
  for (double v : {g.q_w_b.w(), g.q_w_b.x(), g.q_w_b.y(), g.q_w_b.z()}) {
    s.out << ',';
    Put(s.out, v);
  }
  PutVec(s.out, g.v_w);
  PutVec(s.out, g.bg);
  PutVec(s.out, g.ba);
  s.out << '\n';
}

std::string EurocWriter::AddDepth(const std::string& folder, int64_t t_ns, const cv::Mat& depth,
                                  DepthWriteFormat format, double png16_scale) {
  Stream& s = ExtraStream(folder);
  if (depth.type() != CV_32FC1)
    throw DatasetError(s.path, 0, "depth", "depth must be CV_32FC1");
  if (depth.cols != camera_.width || depth.rows != camera_.height)
    throw DatasetError(s.path, 0, "depth", "depth map size differs from the camera size");
  CheckTime(s, t_ns);
  const bool npy = format == DepthWriteFormat::kNpyFloat32 || format == DepthWriteFormat::kNpyFloat16;
  const std::string name = std::to_string(t_ns) + (npy ? ".npy" : ".png");
  const std::string path = (fs::path(mav0_) / folder / "data" / name).string();
  switch (format) {
    case DepthWriteFormat::kNpyFloat32: WriteNpyDepth(path, depth, NpyFloat::kFloat32); break;
    case DepthWriteFormat::kNpyFloat16: WriteNpyDepth(path, depth, NpyFloat::kFloat16); break;
    case DepthWriteFormat::kPng16: WritePng16Depth(path, depth, png16_scale); break;
    case DepthWriteFormat::kPngFloat32Bytes: WritePngFloat32BytesDepth(path, depth); break;
  }
  s.out << t_ns << ',' << name << '\n';
  return path;
}

std::string EurocWriter::AddDepthFromFile(const std::string& folder, int64_t t_ns,
                                          const std::string& depth_path) {
  Stream& s = ExtraStream(folder);
  std::string ext = fs::path(depth_path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".npy" && ext != ".png")
    throw DatasetError(depth_path, 0, "", "depth files must be .npy or .png");
  CheckTime(s, t_ns);
  const std::string name = std::to_string(t_ns) + ext;
  const fs::path path = fs::path(mav0_) / folder / "data" / name;
  CopyFile(depth_path, path);
  s.out << t_ns << ',' << name << '\n';
  return path.string();
}

void EurocWriter::Close() {
  if (closed_) return;
  closed_ = true;
  std::string failed;
  for (auto& [key, s] : streams_) {
    s->out.flush();
    if (!s->out) failed = s->path;
    s->out.close();
  }
  if (!failed.empty()) throw DatasetError(failed, 0, "", "write failed");
}

void WriteEuroc(const Sequence& seq, const std::string& root, const EurocWriterOptions& options,
                const std::string& depth_folder) {
  EurocWriter writer(root, seq.camera, seq.imu, options);
  for (const FrameRecord& f : seq.frames) {
    writer.AddFrameFromFile(f.t_ns, ResolvePath(seq, f.image_path));
    if (!f.depth_path.empty())
      writer.AddDepthFromFile(depth_folder, f.t_ns, ResolvePath(seq, f.depth_path));
  }
  for (const ImuRecord& r : seq.imu_records) writer.AddImu(r);
  for (const GroundTruthRecord& g : seq.ground_truth) writer.AddGroundTruth(g);
  writer.Close();
}

}  // namespace mdevio::datasets
