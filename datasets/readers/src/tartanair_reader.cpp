#include "mdevio/datasets/tartanair_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include <yaml-cpp/yaml.h>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/npy.h"
#include "mdevio/datasets/text_table.h"

namespace fs = std::filesystem;

namespace mdevio::datasets {
namespace {

const std::vector<std::string> kPoseColumns = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};

// Columns of R_n_c are the optical axes expressed in the NED body: x_c = y_n (right),
// y_c = z_n (down), z_c = x_n (forward).
Eigen::Matrix3d RotationNedBodyFromOptical() {
  Eigen::Matrix3d R;
  R << 0, 0, 1,
       1, 0, 0,
       0, 1, 0;
  return R;
}

Eigen::Matrix3d RotationWorldFromNed(WorldFrame world) {
  if (world == WorldFrame::kNed) return Eigen::Matrix3d::Identity();
  return Eigen::Vector3d(1, -1, -1).asDiagonal();  // 180 deg about north: NED -> north-west-up
}

struct Layout {
  bool ground = false;
  fs::path image_dir, depth_dir, pose_file;
  std::string image_suffix, depth_suffix;  // after the NNNNNN index
  DepthFileFormat depth_format = DepthFileFormat::kNpy;
};

Layout ResolveLayout(const fs::path& root, const TartanAirReaderOptions& o) {
  Layout v1;
  v1.image_dir = root / ("image_" + o.v1_side);
  v1.depth_dir = root / ("depth_" + o.v1_side);
  v1.pose_file = root / ("pose_" + o.v1_side + ".txt");
  v1.image_suffix = "_" + o.v1_side + ".png";
  v1.depth_suffix = "_" + o.v1_side + "_depth.npy";
  v1.depth_format = DepthFileFormat::kNpy;
  Layout g;
  g.ground = true;
  g.image_dir = root / ("image_" + o.camera);
  g.depth_dir = root / ("depth_" + o.camera);
  g.pose_file = root / ("pose_" + o.camera + ".txt");
  g.image_suffix = "_" + o.camera + ".png";
  g.depth_suffix = "_" + o.camera + "_depth.png";
  g.depth_format = DepthFileFormat::kPngFloat32Bytes;
  std::error_code ec;
  if (o.layout == TartanLayout::kTartanAirV1) return v1;
  if (o.layout == TartanLayout::kTartanGround) return g;
  if (fs::is_directory(g.image_dir, ec)) return g;
  if (fs::is_directory(v1.image_dir, ec)) return v1;
  throw DatasetError(root.string(), 0, "",
                     "neither " + v1.image_dir.filename().string() + "/ (TartanAir v1) nor " +
                         g.image_dir.filename().string() + "/ (TartanGround) exists");
}

// "000123_left.png" -> 123 when the name is digits + suffix; -1 when the suffix differs.
long ParseIndex(const std::string& name, const std::string& suffix, const std::string& path) {
  if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(),
                                                   suffix) != 0)
    return -1;
  const std::string digits = name.substr(0, name.size() - suffix.size());
  if (digits.empty() || digits.size() > 9 ||
      digits.find_first_not_of("0123456789") != std::string::npos)
    throw DatasetError(path, 0, "file name",
                       "expected NNNNNN" + suffix + " (a frame index and the suffix)");
  return std::stol(digits);
}

std::vector<double> ReadNpyVector(const fs::path& p, std::size_t cols, std::size_t* rows) {
  const NpyArray a = ReadNpy(p.string());
  const bool ok = cols == 1 ? (a.shape.size() == 1 || (a.shape.size() == 2 && a.shape[1] == 1))
                            : (a.shape.size() == 2 && a.shape[1] == cols);
  if (!ok) {
    std::string s;
    for (std::size_t d : a.shape) s += (s.empty() ? "" : ", ") + std::to_string(d);
    throw DatasetError(p.string(), 0, "shape",
                       "expected (N" + std::string(cols == 1 ? "," : ", " + std::to_string(cols)) +
                           "), got (" + s + ")");
  }
  *rows = a.shape[0];
  std::vector<double> v = NpyToDoubles(a);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw DatasetError(p.string(), 0, "data",
                         "non-finite value at row " + std::to_string(i / cols));
  return v;
}

int64_t SecondsToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

void ReadImu(const fs::path& imu_dir, Sequence* seq) {
  std::size_t nt = 0, na = 0, ng = 0;
  const std::vector<double> t = ReadNpyVector(imu_dir / "imu_time.npy", 1, &nt);
  const std::vector<double> acc = ReadNpyVector(imu_dir / "acc.npy", 3, &na);
  const std::vector<double> gyr = ReadNpyVector(imu_dir / "gyro.npy", 3, &ng);
  if (na != nt || ng != nt)
    throw DatasetError(imu_dir.string(), 0, "",
                       "imu_time.npy has " + std::to_string(nt) + " rows, acc.npy " +
                           std::to_string(na) + ", gyro.npy " + std::to_string(ng));
  seq->imu_records.reserve(nt);
  for (std::size_t i = 0; i < nt; ++i) {
    ImuRecord r;
    r.t_ns = SecondsToNs(t[i]);
    CheckIncreasing(i ? seq->imu_records.back().t_ns : 0, r.t_ns, i > 0,
                    (imu_dir / "imu_time.npy").string(), 0, "row " + std::to_string(i));
    r.acc = Eigen::Vector3d(acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]);
    r.gyr = Eigen::Vector3d(gyr[3 * i], gyr[3 * i + 1], gyr[3 * i + 2]);
    seq->imu_records.push_back(r);
  }
  if (nt >= 2) {
    std::vector<int64_t> dt;
    for (std::size_t i = 1; i < nt; ++i)
      dt.push_back(seq->imu_records[i].t_ns - seq->imu_records[i - 1].t_ns);
    std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
    seq->imu.rate_hz = 1e9 / static_cast<double>(dt[dt.size() / 2]);
  }
}

}  // namespace

CameraCalibration TartanAirV1Camera() {
  CameraCalibration c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 320;
  c.cx = 320;
  c.cy = 240;
  c.distortion_model = "none";
  c.distortion.clear();
  c.rate_hz = 10;
  return c;
}

CameraCalibration TartanGroundCamera() {
  CameraCalibration c = TartanAirV1Camera();
  c.height = 640;
  c.cy = 320;
  return c;
}

Eigen::Isometry3d TartanNedPoseToCamera(const Eigen::Vector3d& t_ned,
                                        const Eigen::Quaterniond& q_ned_body, WorldFrame world) {
  const Eigen::Matrix3d R_W_N = RotationWorldFromNed(world);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_W_N * q_ned_body.normalized().toRotationMatrix() * RotationNedBodyFromOptical();
  T.translation() = R_W_N * t_ned;
  return T;
}

Sequence ReadTartanAir(const std::string& root_in, const TartanAirReaderOptions& options) {
  std::error_code ec;
  const fs::path root = fs::absolute(fs::path(root_in), ec);
  if (!fs::is_directory(root, ec)) throw DatasetError(root_in, 0, "", "folder does not exist");
  const Layout layout = ResolveLayout(root, options);
  if (!fs::is_directory(layout.image_dir, ec))
    throw DatasetError(layout.image_dir.string(), 0, "", "image folder does not exist");
  if (!fs::is_regular_file(layout.pose_file, ec))
    throw DatasetError(layout.pose_file.string(), 0, "", "pose file does not exist");

  Sequence seq;
  seq.root = root.string();
  seq.name = root.filename().string();
  seq.camera = layout.ground ? TartanGroundCamera() : TartanAirV1Camera();
  seq.camera.rate_hz = options.rate_hz;
  seq.imu = ImuCalibration{};

  // Poses: one line per frame index.
  const TextTable poses = ReadTextTable(layout.pose_file.string(), Separator::kWhitespace);
  if (poses.rows.empty()) throw DatasetError(poses.path, 0, "", "no poses");
  std::vector<Eigen::Isometry3d> T_w_c;
  T_w_c.reserve(poses.rows.size());
  for (const TextRow& row : poses.rows) {
    const RowParser p(poses, row, kPoseColumns);
    const Eigen::Vector3d t(p.Double(0), p.Double(1), p.Double(2));
    const Eigen::Quaterniond q(p.Double(6), p.Double(3), p.Double(4), p.Double(5));
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw DatasetError(poses.path, row.line, "qw",
                         "quaternion norm " + std::to_string(q.norm()) + " is not 1");
    T_w_c.push_back(TartanNedPoseToCamera(t, q, options.world));
  }

  // Frame times: cam_time.npy when it exists (TartanGround), else index / rate.
  std::vector<int64_t> cam_t_ns;
  const fs::path imu_dir = root / "imu";
  if (layout.ground && fs::is_regular_file(imu_dir / "cam_time.npy", ec)) {
    std::size_t n = 0;
    for (double s : ReadNpyVector(imu_dir / "cam_time.npy", 1, &n))
      cam_t_ns.push_back(SecondsToNs(s));
    if (n != T_w_c.size())
      throw DatasetError((imu_dir / "cam_time.npy").string(), 0, "shape",
                         std::to_string(n) + " camera times for " + std::to_string(T_w_c.size()) +
                             " poses in " + layout.pose_file.filename().string());
  }
  const auto time_of = [&](std::size_t index) -> int64_t {
    if (!cam_t_ns.empty()) return cam_t_ns[index];
    return static_cast<int64_t>(std::llround(static_cast<double>(index) * 1e9 / options.rate_hz));
  };

  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    GroundTruthRecord g;
    g.t_ns = time_of(i);
    CheckIncreasing(i ? seq.ground_truth.back().t_ns : 0, g.t_ns, i > 0, layout.pose_file.string(),
                    poses.rows[i].line, "time of the pose");
    g.p_w_b = T_w_c[i].translation();
    g.q_w_b = Eigen::Quaterniond(T_w_c[i].linear());
    seq.ground_truth.push_back(g);
  }

  // Frames: the images present (a fragment may hold a subset), in index order.
  std::map<long, fs::path> images;
  for (const auto& e : fs::directory_iterator(layout.image_dir)) {
    if (!e.is_regular_file()) continue;
    const long idx = ParseIndex(e.path().filename().string(), layout.image_suffix, e.path().string());
    if (idx < 0) continue;  // other files (e.g. thumbnails) are not frames
    if (idx >= static_cast<long>(T_w_c.size()))
      throw DatasetError(e.path().string(), 0, "file name",
                         "frame index " + std::to_string(idx) + " has no pose (" +
                             layout.pose_file.filename().string() + " has " +
                             std::to_string(T_w_c.size()) + " lines)");
    images[idx] = e.path();
  }
  if (images.empty())
    throw DatasetError(layout.image_dir.string(), 0, "",
                       "no images named NNNNNN" + layout.image_suffix);
  const bool has_depth_dir = fs::is_directory(layout.depth_dir, ec);
  if (options.require_depth && !has_depth_dir)
    throw DatasetError(layout.depth_dir.string(), 0, "", "depth required but folder does not exist");
  for (const auto& [idx, path] : images) {
    FrameRecord f;
    f.t_ns = time_of(static_cast<std::size_t>(idx));
    f.image_path = path.string();
    if (has_depth_dir) {
      char buf[16];
      std::snprintf(buf, sizeof(buf), "%06ld", idx);
      const fs::path d = layout.depth_dir / (std::string(buf) + layout.depth_suffix);
      if (fs::is_regular_file(d, ec)) {
        f.depth_path = d.string();
      } else if (options.require_depth) {
        throw DatasetError(d.string(), 0, "", "depth file for frame " + std::to_string(idx) +
                                                  " does not exist");
      }
    }
    seq.frames.push_back(f);
  }

  if (layout.ground && fs::is_directory(imu_dir, ec) &&
      fs::is_regular_file(imu_dir / "imu_time.npy", ec)) {
    ReadImu(imu_dir, &seq);
    seq.imu.T_b_i.linear() = RotationNedBodyFromOptical().transpose();  // R_c_n
  }
  if (layout.ground) {
    const fs::path meta = root / (root.filename().string() + "_metadata.json");
    if (fs::is_regular_file(meta, ec)) {
      try {
        YAML::LoadFile(meta.string());  // JSON is YAML; only well-formedness is checked
      } catch (const YAML::Exception& e) {
        throw DatasetError(meta.string(), e.mark.line >= 0 ? e.mark.line + 1 : 0, "",
                           "malformed JSON: " + e.msg);
      }
    }
  }

  const std::size_t n = options.check_all_image_sizes ? seq.frames.size() : 1;
  for (std::size_t i = 0; i < n; ++i)
    LoadImage(seq.frames[i].image_path, seq.camera.width, seq.camera.height,
              ImageColor::kUnchanged);
  if (!seq.frames.front().depth_path.empty()) {
    DepthSourceConfig cfg;
    cfg.format = layout.depth_format;
    ReadDepthMap(seq.frames.front().depth_path, cfg, seq.camera.width, seq.camera.height);
  }
  return seq;
}

}  // namespace mdevio::datasets
