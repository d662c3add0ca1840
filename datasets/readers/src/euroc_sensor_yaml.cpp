#include "mdevio/datasets/euroc_sensor_yaml.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

int LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;  // yaml-cpp counts from 0
}

YAML::Node LoadYaml(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw DatasetError(path, 0, "", "cannot open file");
  } catch (const YAML::Exception& e) {
    throw DatasetError(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "",
                       "YAML syntax error: " + e.msg);
  }
}

YAML::Node Require(const YAML::Node& map, const std::string& key, const std::string& path) {
  if (!map.IsMap()) throw DatasetError(path, LineOf(map), key, "expected a YAML mapping");
  YAML::Node node = map[key];
  if (!node.IsDefined() || node.IsNull())
    throw DatasetError(path, LineOf(map), key, "missing key");
  return node;
}

double AsDouble(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsScalar()) throw DatasetError(path, LineOf(node), key, "expected a number");
  double v = 0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw DatasetError(path, LineOf(node), key, "'" + node.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v))
    throw DatasetError(path, LineOf(node), key, "'" + node.Scalar() + "' is not finite");
  return v;
}

int AsInt(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsScalar()) throw DatasetError(path, LineOf(node), key, "expected an integer");
  try {
    return node.as<int>();
  } catch (const YAML::Exception&) {
    throw DatasetError(path, LineOf(node), key, "'" + node.Scalar() + "' is not an integer");
  }
}

std::string AsString(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsScalar()) throw DatasetError(path, LineOf(node), key, "expected a string");
  return node.Scalar();
}

std::vector<double> AsDoubles(const YAML::Node& node, const std::string& path,
                              const std::string& key, std::size_t expected_size) {
  if (!node.IsSequence()) throw DatasetError(path, LineOf(node), key, "expected a list");
  if (node.size() != expected_size)
    throw DatasetError(path, LineOf(node), key,
                       "expected " + std::to_string(expected_size) + " values, found " +
                           std::to_string(node.size()));
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i)
    out.push_back(AsDouble(node[i], path, key + "[" + std::to_string(i) + "]"));
  return out;
}

// T_BS: sensor in body, a row-major 4x4 with a rigid upper 3x3.
Eigen::Isometry3d ReadTbs(const YAML::Node& root, const std::string& path) {
  const YAML::Node tbs = Require(root, "T_BS", path);
  const int rows = AsInt(Require(tbs, "rows", path), path, "T_BS.rows");
  const int cols = AsInt(Require(tbs, "cols", path), path, "T_BS.cols");
  if (rows != 4 || cols != 4)
    throw DatasetError(path, LineOf(tbs), "T_BS", "expected rows: 4 and cols: 4");
  const std::vector<double> d = AsDoubles(Require(tbs, "data", path), path, "T_BS.data", 16);
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = d[4 * r + c];
  const Eigen::RowVector4d last(0, 0, 0, 1);
  if ((m.row(3) - last).norm() > 1e-9)
    throw DatasetError(path, LineOf(tbs), "T_BS.data", "last row must be 0 0 0 1");
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  // Tolerance: the real files hold 12 significant digits, far better than 1e-6.
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    throw DatasetError(path, LineOf(tbs), "T_BS.data", "rotation part is not a rotation matrix");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = m;  // kept as given, so that a read-write round trip is exact
  return T;
}

std::string Num(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);  // shortest exact form
  return std::string(buf, res.ptr);
}

void WriteTbs(std::ostream& out, const Eigen::Isometry3d& T) {
  const Eigen::Matrix4d& m = T.matrix();
  out << "# Sensor extrinsics wrt. the body-frame.\n"
      << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) {
    if (r > 0) out << ",\n         ";
    for (int c = 0; c < 4; ++c) out << (c > 0 ? ", " : "") << Num(m(r, c));
  }
  out << "]\n";
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw DatasetError(path, 0, "", "cannot create file");
  out << text;
  if (!out) throw DatasetError(path, 0, "", "write failed");
}

}  // namespace

CameraCalibration ReadEurocCameraYaml(const std::string& path) {
  const YAML::Node root = LoadYaml(path);
  if (!root.IsMap()) throw DatasetError(path, 0, "", "expected a YAML mapping at top level");
  CameraCalibration cam;
  cam.T_b_c = ReadTbs(root, path);
  cam.rate_hz = AsDouble(Require(root, "rate_hz", path), path, "rate_hz");
  const YAML::Node res = Require(root, "resolution", path);
  AsDoubles(res, path, "resolution", 2);  // a list of two numbers
  cam.width = AsInt(res[0], path, "resolution[0]");
  cam.height = AsInt(res[1], path, "resolution[1]");
  if (cam.width <= 0 || cam.height <= 0)
    throw DatasetError(path, LineOf(res), "resolution", "width and height must be positive");
  cam.camera_model = AsString(Require(root, "camera_model", path), path, "camera_model");
  if (cam.camera_model != "pinhole")
    throw DatasetError(path, LineOf(root["camera_model"]), "camera_model",
                       "unsupported camera model '" + cam.camera_model + "' (supported: pinhole)");
  const YAML::Node intr = Require(root, "intrinsics", path);
  const std::vector<double> k = AsDoubles(intr, path, "intrinsics", 4);
  cam.fx = k[0];
  cam.fy = k[1];
  cam.cx = k[2];
  cam.cy = k[3];
  if (cam.fx <= 0 || cam.fy <= 0)
    throw DatasetError(path, LineOf(intr), "intrinsics", "focal lengths must be positive");
  const YAML::Node dm = Require(root, "distortion_model", path);
  const std::string model = AsString(dm, path, "distortion_model");
  if (model == "radial-tangential" || model == "radtan") {
    cam.distortion_model = "radtan";
  } else if (model == "equidistant") {
    cam.distortion_model = "equidistant";
  } else {
    throw DatasetError(path, LineOf(dm), "distortion_model",
                       "unsupported distortion model '" + model +
                           "' (supported: radial-tangential, equidistant)");
  }
  cam.distortion = AsDoubles(Require(root, "distortion_coefficients", path), path,
                             "distortion_coefficients", 4);
  return cam;
}

ImuCalibration ReadEurocImuYaml(const std::string& path) {
  const YAML::Node root = LoadYaml(path);
  if (!root.IsMap()) throw DatasetError(path, 0, "", "expected a YAML mapping at top level");
  ImuCalibration imu;
  imu.T_b_i = ReadTbs(root, path);
  imu.rate_hz = AsDouble(Require(root, "rate_hz", path), path, "rate_hz");
  imu.gyr_n = AsDouble(Require(root, "gyroscope_noise_density", path), path,
                       "gyroscope_noise_density");
  imu.gyr_w = AsDouble(Require(root, "gyroscope_random_walk", path), path,
                       "gyroscope_random_walk");
  imu.acc_n = AsDouble(Require(root, "accelerometer_noise_density", path), path,
                       "accelerometer_noise_density");
  imu.acc_w = AsDouble(Require(root, "accelerometer_random_walk", path), path,
                       "accelerometer_random_walk");
  return imu;
}

void WriteEurocCameraYaml(const std::string& path, const CameraCalibration& cam,
                          const std::string& comment) {
  std::ostringstream out;
  out << "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: " << comment
      << "\n\n";
  WriteTbs(out, cam.T_b_c);
  out << "\n# Camera specific definitions.\n"
      << "rate_hz: " << Num(cam.rate_hz) << "\n"
      << "resolution: [" << cam.width << ", " << cam.height << "]\n"
      << "camera_model: " << (cam.camera_model.empty() ? "pinhole" : cam.camera_model) << "\n"
      << "intrinsics: [" << Num(cam.fx) << ", " << Num(cam.fy) << ", " << Num(cam.cx) << ", "
      << Num(cam.cy) << "] #fu, fv, cu, cv\n";
  std::vector<double> d = cam.distortion;
  std::string model;
  if (cam.distortion_model == "radtan" || cam.distortion_model == "radial-tangential") {
    model = "radial-tangential";
  } else if (cam.distortion_model == "equidistant") {
    model = "equidistant";
  } else if (cam.distortion_model == "none" || cam.distortion_model.empty()) {
    model = "radial-tangential";
    d.assign(4, 0.0);
  } else {
    throw DatasetError(path, 0, "distortion_model",
                       "cannot write unsupported distortion model '" + cam.distortion_model + "'");
  }
  if (d.empty()) d.assign(4, 0.0);
  if (d.size() != 4)
    throw DatasetError(path, 0, "distortion_coefficients",
                       "expected 4 coefficients, got " + std::to_string(d.size()));
  out << "distortion_model: " << model << "\n"
      << "distortion_coefficients: [" << Num(d[0]) << ", " << Num(d[1]) << ", " << Num(d[2])
      << ", " << Num(d[3]) << "]\n";
  WriteFile(path, out.str());
}

void WriteEurocImuYaml(const std::string& path, const ImuCalibration& imu,
                       const std::string& comment) {
  std::ostringstream out;
  out << "%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\ncomment: " << comment
      << "\n\n";
  WriteTbs(out, imu.T_b_i);
  out << "rate_hz: " << Num(imu.rate_hz) << "\n\n"
      << "# inertial sensor noise model parameters (static)\n"
      << "gyroscope_noise_density: " << Num(imu.gyr_n) << "     # [ rad / s / sqrt(Hz) ]\n"
      << "gyroscope_random_walk: " << Num(imu.gyr_w) << "       # [ rad / s^2 / sqrt(Hz) ]\n"
      << "accelerometer_noise_density: " << Num(imu.acc_n) << "  # [ m / s^2 / sqrt(Hz) ]\n"
      << "accelerometer_random_walk: " << Num(imu.acc_w) << "    # [ m / s^3 / sqrt(Hz) ]\n";
  WriteFile(path, out.str());
}

}  // namespace mdevio::datasets
