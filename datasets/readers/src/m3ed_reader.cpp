#include "mdevio/datasets/m3ed_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/hdf5_file.h"
#include "mdevio/datasets/text_table.h"

namespace fs = std::filesystem;

namespace mdevio::datasets {
namespace {

const char kRefPrefix[] = "hdf5:";

Eigen::Matrix4d Matrix4(const std::vector<double>& v, const std::string& file,
                        const std::string& field) {
  if (v.size() != 16) throw DatasetError(file, 0, field, "expected a 4x4 matrix");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9 ||
      (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-5 || R.determinant() < 0)
    throw DatasetError(file, 0, field, "not a rigid transformation");
  return m;
}

std::string DistortionName(const std::string& model, const std::string& file,
                           const std::string& field) {
  if (model == "radtan" || model == "radial-tangential") return "radtan";
  if (model == "equidistant") return "equidistant";
  throw DatasetError(file, 0, field,
                     "unsupported distortion model '" + model + "' (radtan, equidistant)");
}

void CheckCamera(const CameraCalibration& c, const std::string& file) {
  if (c.camera_model != "pinhole")
    throw DatasetError(file, 0, "camera_model",
                       "unsupported camera model '" + c.camera_model + "' (pinhole)");
  if (c.distortion.size() != 4)
    throw DatasetError(file, 0, "distortion_coeffs", "expected 4 coefficients");
  if (c.width <= 0 || c.height <= 0 || c.fx <= 0 || c.fy <= 0)
    throw DatasetError(file, 0, "intrinsics/resolution", "must be positive");
}

CameraCalibration CameraFromFile(const Hdf5File& f, const M3edReaderOptions& o) {
  const std::string calib = o.camera_group + "/calib";
  if (!f.Exists(calib))
    throw DatasetError(f.path(), 0, calib,
                       "no calibration group in the file; pass M3edReaderOptions::camchain_yaml");
  CameraCalibration c;
  c.camera_model = f.ReadString(calib + "/camera_model");
  c.distortion_model =
      DistortionName(f.ReadString(calib + "/distortion_model"), f.path(), calib + "/distortion_model");
  const std::vector<double> k = f.ReadDoubles(calib + "/intrinsics");
  if (k.size() != 4) throw DatasetError(f.path(), 0, calib + "/intrinsics", "expected 4 values");
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];
  c.distortion = f.ReadDoubles(calib + "/distortion_coeffs");
  const std::vector<double> res = f.ReadDoubles(calib + "/resolution");
  if (res.size() != 2) throw DatasetError(f.path(), 0, calib + "/resolution", "expected [w, h]");
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  CheckCamera(c, f.path());
  const std::string imu_calib = o.imu_group + "/calib/T_to_prophesee_left";
  const Eigen::Matrix4d T_pl_cam =
      Matrix4(f.ReadDoubles(calib + "/T_to_prophesee_left"), f.path(), calib + "/T_to_prophesee_left");
  const Eigen::Matrix4d T_pl_imu = Matrix4(f.ReadDoubles(imu_calib), f.path(), imu_calib);
  c.T_b_c.matrix() = T_pl_imu.inverse() * T_pl_cam;  // T_imu_cam
  return c;
}

int YamlLine(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

YAML::Node LoadYaml(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw DatasetError(path, 0, "", "file does not exist");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw DatasetError(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "", "YAML error: " + e.msg);
  }
}

YAML::Node Key(const YAML::Node& map, const std::string& key, const std::string& path,
               const std::string& where) {
  const YAML::Node n = map[key];
  if (!n.IsDefined() || n.IsNull()) throw DatasetError(path, YamlLine(map), where + key, "missing key");
  return n;
}

std::vector<double> Numbers(const YAML::Node& n, const std::string& path, const std::string& field) {
  std::vector<double> out;
  const auto add = [&](const YAML::Node& x) {
    try {
      out.push_back(x.as<double>());
    } catch (const YAML::Exception&) {
      throw DatasetError(path, YamlLine(x), field, "'" + x.Scalar() + "' is not a number");
    }
  };
  if (!n.IsSequence()) throw DatasetError(path, YamlLine(n), field, "expected a list");
  for (const auto& x : n) {
    if (x.IsSequence()) {
      for (const auto& y : x) add(y);  // rows of a matrix
    } else {
      add(x);
    }
  }
  return out;
}

CameraCalibration CameraFromYaml(const M3edReaderOptions& o) {
  const std::string& path = o.camchain_yaml;
  const YAML::Node root = LoadYaml(path);
  if (!root.IsMap()) throw DatasetError(path, 0, "", "expected a mapping of cameras");
  std::string key = o.camchain_camera;
  if (key.empty()) {
    for (const auto& kv : root) {
      const YAML::Node topic = kv.second["rostopic"];
      if (topic.IsDefined() && topic.IsScalar() &&
          topic.Scalar().find(o.camera_group + "/") != std::string::npos) {
        key = kv.first.as<std::string>();
        break;
      }
    }
    if (key.empty())
      throw DatasetError(path, 0, "rostopic",
                         "no camera whose rostopic contains '" + o.camera_group + "/'");
  }
  const YAML::Node cam = Key(root, key, path, "");
  const std::string w = key + ".";
  CameraCalibration c;
  c.camera_model = Key(cam, "camera_model", path, w).as<std::string>();
  c.distortion_model = DistortionName(Key(cam, "distortion_model", path, w).as<std::string>(),
                                      path, w + "distortion_model");
  const std::vector<double> k = Numbers(Key(cam, "intrinsics", path, w), path, w + "intrinsics");
  if (k.size() != 4) throw DatasetError(path, YamlLine(cam["intrinsics"]), w + "intrinsics",
                                        "expected 4 values");
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];
  c.distortion = Numbers(Key(cam, "distortion_coeffs", path, w), path, w + "distortion_coeffs");
  const std::vector<double> res = Numbers(Key(cam, "resolution", path, w), path, w + "resolution");
  if (res.size() != 2)
    throw DatasetError(path, YamlLine(cam["resolution"]), w + "resolution", "expected [w, h]");
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  CheckCamera(c, path);
  const Eigen::Matrix4d T_cam_imu =
      Matrix4(Numbers(Key(cam, "T_cam_imu", path, w), path, w + "T_cam_imu"), path, w + "T_cam_imu");
  c.T_b_c.matrix() = T_cam_imu.inverse();
  return c;
}

void ImuNoise(const M3edReaderOptions& o, ImuCalibration* imu) {
  if (o.imu_yaml.empty()) {
    imu->acc_n = 1.372e-3;
    imu->acc_w = 5.0e-5;
    imu->gyr_n = 6.10866e-05;
    imu->gyr_w = 4.0e-6;
    return;
  }
  YAML::Node root = LoadYaml(o.imu_yaml);
  if (root["imu0"].IsDefined()) root = root["imu0"];  // Kalibr imu chain files nest it
  const auto get = [&](const char* key) {
    const YAML::Node n = Key(root, key, o.imu_yaml, "");
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      throw DatasetError(o.imu_yaml, YamlLine(n), key, "'" + n.Scalar() + "' is not a number");
    }
  };
  imu->acc_n = get("accelerometer_noise_density");
  imu->acc_w = get("accelerometer_random_walk");
  imu->gyr_n = get("gyroscope_noise_density");
  imu->gyr_w = get("gyroscope_random_walk");
}

double MedianRateHz(const std::vector<int64_t>& t_ns) {
  if (t_ns.size() < 2) return 0;
  std::vector<int64_t> dt;
  for (std::size_t i = 1; i < t_ns.size(); ++i) dt.push_back(t_ns[i] - t_ns[i - 1]);
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return 1e9 / static_cast<double>(dt[dt.size() / 2]);
}

}  // namespace

std::string Hdf5ImageRef(const std::string& file, const std::string& dataset, std::size_t index) {
  return kRefPrefix + file + "|" + dataset + "|" + std::to_string(index);
}

bool IsHdf5ImageRef(const std::string& path) { return path.rfind(kRefPrefix, 0) == 0; }

cv::Mat LoadHdf5Image(const std::string& ref) {
  const std::size_t b = ref.rfind('|');
  const std::size_t a = b == std::string::npos ? b : ref.rfind('|', b - 1);
  if (!IsHdf5ImageRef(ref) || a == std::string::npos)
    throw DatasetError(ref, 0, "", "not an HDF5 image reference (hdf5:<file>|<dataset>|<index>)");
  const std::string file = ref.substr(5, a - 5);
  const std::string dataset = ref.substr(a + 1, b - a - 1);
  const std::size_t index = std::stoull(ref.substr(b + 1));
  const Hdf5File f(file, Hdf5File::Mode::kReadOnly);
  const std::vector<std::size_t> shape = f.Shape(dataset);
  const bool ok = (shape.size() == 3) || (shape.size() == 4 && (shape[3] == 1 || shape[3] == 3));
  if (!ok) throw DatasetError(file, 0, dataset, "expected (N, H, W) or (N, H, W, 1|3) images");
  const int channels = shape.size() == 4 ? static_cast<int>(shape[3]) : 1;
  std::vector<uint8_t> pixels = f.ReadUint8Slice(dataset, index);
  cv::Mat img(static_cast<int>(shape[1]), static_cast<int>(shape[2]), CV_8UC(channels));
  std::copy(pixels.begin(), pixels.end(), img.data);
  return img;
}

Sequence ReadM3ed(const std::string& h5_path, const M3edReaderOptions& o) {
  std::error_code ec;
  const std::string path = fs::absolute(h5_path, ec).string();
  const Hdf5File f(path, Hdf5File::Mode::kReadOnly);
  const std::string images = o.camera_group + "/data";
  for (const std::string& name : {images, o.image_times, o.imu_group + "/accel",
                                  o.imu_group + "/omega", o.imu_group + "/ts"})
    if (!f.Exists(name)) throw DatasetError(path, 0, name, "dataset does not exist");

  Sequence seq;
  seq.root = fs::path(path).parent_path().string();
  seq.name = fs::path(path).stem().string();
  seq.camera = o.camchain_yaml.empty() ? CameraFromFile(f, o) : CameraFromYaml(o);
  ImuNoise(o, &seq.imu);

  const std::vector<std::size_t> shape = f.Shape(images);
  if (!(shape.size() == 3 || (shape.size() == 4 && (shape[3] == 1 || shape[3] == 3))))
    throw DatasetError(path, 0, images, "expected uint8 (N, H, W) or (N, H, W, 1) images");
  if (!f.IsInteger(images)) throw DatasetError(path, 0, images, "expected uint8 images");
  if (static_cast<int>(shape[2]) != seq.camera.width ||
      static_cast<int>(shape[1]) != seq.camera.height)
    throw DatasetError(path, 0, images,
                       "images are " + std::to_string(shape[2]) + "x" + std::to_string(shape[1]) +
                           ", calibration resolution is " + std::to_string(seq.camera.width) +
                           "x" + std::to_string(seq.camera.height));
  if (!f.IsInteger(o.image_times))
    throw DatasetError(path, 0, o.image_times, "expected integer timestamps (microseconds)");
  const std::vector<int64_t> ts = f.ReadInt64(o.image_times);
  if (ts.size() != shape[0])
    throw DatasetError(path, 0, o.image_times,
                       std::to_string(ts.size()) + " timestamps for " + std::to_string(shape[0]) +
                           " images in " + images);
  std::vector<int64_t> frame_t;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    FrameRecord fr;
    fr.t_ns = ts[i] * o.time_unit_ns;
    CheckIncreasing(i ? seq.frames.back().t_ns : 0, fr.t_ns, i > 0, path, 0,
                    o.image_times + "[" + std::to_string(i) + "]");
    fr.image_path = Hdf5ImageRef(path, images, i);
    seq.frames.push_back(fr);
    frame_t.push_back(fr.t_ns);
  }
  seq.camera.rate_hz = MedianRateHz(frame_t);
  // The unit is not stored in the file; a wrong one shows as an absurd frame rate.
  if (frame_t.size() >= 2 && (seq.camera.rate_hz < 0.5 || seq.camera.rate_hz > 1000))
    throw DatasetError(path, 0, o.image_times,
                       "frame rate " + std::to_string(seq.camera.rate_hz) +
                           " Hz is implausible: are the timestamps in microseconds "
                           "(M3edReaderOptions::time_unit_ns)?");

  const std::string acc_name = o.imu_group + "/accel", gyr_name = o.imu_group + "/omega",
                    ts_name = o.imu_group + "/ts";
  if (!f.IsInteger(ts_name))
    throw DatasetError(path, 0, ts_name, "expected integer timestamps (microseconds)");
  const std::vector<int64_t> its = f.ReadInt64(ts_name);
  const std::vector<double> acc = f.ReadDoubles(acc_name);
  const std::vector<double> gyr = f.ReadDoubles(gyr_name);
  const std::vector<std::size_t> acc_shape = f.Shape(acc_name), gyr_shape = f.Shape(gyr_name);
  if (acc_shape.size() != 2 || acc_shape[1] != 3)
    throw DatasetError(path, 0, acc_name, "expected shape (M, 3)");
  if (gyr_shape.size() != 2 || gyr_shape[1] != 3)
    throw DatasetError(path, 0, gyr_name, "expected shape (M, 3)");
  if (acc_shape[0] != its.size() || gyr_shape[0] != its.size())
    throw DatasetError(path, 0, ts_name,
                       std::to_string(its.size()) + " timestamps, " + std::to_string(acc_shape[0]) +
                           " accel rows, " + std::to_string(gyr_shape[0]) + " omega rows");
  std::vector<int64_t> imu_t;
  for (std::size_t i = 0; i < its.size(); ++i) {
    ImuRecord r;
    r.acc = Eigen::Vector3d(acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]);
    r.gyr = Eigen::Vector3d(gyr[3 * i], gyr[3 * i + 1], gyr[3 * i + 2]);
    if (!r.acc.allFinite() || !r.gyr.allFinite()) continue;  // M3ED's NaN-filled gaps
    r.t_ns = its[i] * o.time_unit_ns;
    CheckIncreasing(imu_t.empty() ? 0 : imu_t.back(), r.t_ns, !imu_t.empty(), path, 0,
                    ts_name + "[" + std::to_string(i) + "]");
    seq.imu_records.push_back(r);
    imu_t.push_back(r.t_ns);
  }
  if (seq.imu_records.empty()) throw DatasetError(path, 0, acc_name, "no finite IMU samples");
  seq.imu.rate_hz = MedianRateHz(imu_t);
  return seq;
}

}  // namespace mdevio::datasets
