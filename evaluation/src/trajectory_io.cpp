#include "mdevio/evaluation/trajectory_io.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <Eigen/SVD>

namespace mdevio {
namespace evaluation {
namespace {

// Location of a line for error messages: "file:line".
struct LineRef {
  const std::string& path;
  int line;
};

[[noreturn]] void Fail(const LineRef& where, const std::string& what) {
  throw FileFormatError(where.path + ":" + std::to_string(where.line) + ": " + what);
}

std::vector<std::string_view> Split(std::string_view s, bool comma_only) {
  std::vector<std::string_view> tokens;
  auto is_sep = [comma_only](char c) {
    return comma_only ? c == ',' : (c == ' ' || c == '\t' || c == ',');
  };
  auto trim = [](std::string_view t) {
    while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
    while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
    return t;
  };
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || is_sep(s[i])) {
      std::string_view tok = trim(s.substr(start, i - start));
      // Whitespace runs separate once; with commas, an empty field is a real (bad) field.
      if (!tok.empty() || comma_only) tokens.push_back(tok);
      start = i + 1;
    }
  }
  return tokens;
}

double ParseDouble(std::string_view tok, const LineRef& where, const char* field, int column) {
  double value = 0.0;
  const char* begin = tok.data();
  const char* end = tok.data() + tok.size();
  if (!tok.empty() && *begin == '+') ++begin;  // from_chars rejects a leading '+'
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  const std::string prefix =
      "field '" + std::string(field) + "' (column " + std::to_string(column) + "): '" +
      std::string(tok) + "'";
  if (tok.empty() || ec != std::errc() || ptr != end) Fail(where, prefix + " is not a number");
  if (!std::isfinite(value)) Fail(where, prefix + " is not finite");
  return value;
}

// Content lines: skips empty lines and '#' comments, strips '\r'. Calls fn(line_view, LineRef).
template <typename Fn>
void ForEachDataLine(const std::string& path, Fn fn) {
  std::ifstream in(path);
  if (!in) throw FileFormatError(path + ": cannot open file");
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string_view v(line);
    const std::size_t first = v.find_first_not_of(" \t");
    if (first == std::string_view::npos || v[first] == '#') continue;
    fn(v.substr(first), LineRef{path, line_no});
  }
  if (in.bad()) throw FileFormatError(path + ": read error");
}

void CheckColumns(const std::vector<std::string_view>& tokens, std::size_t expected,
                  bool at_least, const LineRef& where, const char* layout) {
  const bool ok = at_least ? tokens.size() >= expected : tokens.size() == expected;
  if (!ok) {
    Fail(where, "expected " + std::string(at_least ? "at least " : "") +
                    std::to_string(expected) + " columns (" + layout + "), found " +
                    std::to_string(tokens.size()));
  }
}

Eigen::Quaterniond UnitQuaternion(double x, double y, double z, double w, const LineRef& where) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (std::abs(n - 1.0) > 1e-2) {
    std::ostringstream msg;
    msg << "quaternion has norm " << n << ", not a unit quaternion (wrong column order?)";
    Fail(where, msg.str());
  }
  q.coeffs() /= n;
  return q;
}

void CheckIncreasing(const Trajectory& traj, double t, const LineRef& where) {
  if (!traj.empty() && !(t > traj.t_s.back())) {
    std::ostringstream msg;
    msg << std::setprecision(17) << "field 'timestamp': " << t
        << " is not greater than the previous timestamp " << traj.t_s.back();
    Fail(where, msg.str());
  }
}

void CheckNotEmpty(const Trajectory& traj, const std::string& path) {
  if (traj.empty()) throw FileFormatError(path + ": no poses in file");
}

}  // namespace

TrajectoryFormat ParseTrajectoryFormat(const std::string& name) {
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "kitti") return TrajectoryFormat::kKitti;
  if (name == "euroc") return TrajectoryFormat::kEuroc;
  throw std::invalid_argument("unknown trajectory format '" + name +
                              "' (expected tum, kitti or euroc)");
}

Trajectory ReadTum(const std::string& path) {
  static const char* kFields[8] = {"t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  Trajectory traj;
  ForEachDataLine(path, [&](std::string_view line, const LineRef& where) {
    const auto tokens = Split(line, /*comma_only=*/false);
    CheckColumns(tokens, 8, false, where, "t tx ty tz qx qy qz qw");
    double v[8];
    for (int k = 0; k < 8; ++k) v[k] = ParseDouble(tokens[k], where, kFields[k], k + 1);
    CheckIncreasing(traj, v[0], where);
    traj.push_back(v[0], Eigen::Vector3d(v[1], v[2], v[3]),
                   UnitQuaternion(v[4], v[5], v[6], v[7], where));
  });
  CheckNotEmpty(traj, path);
  return traj;
}

Trajectory ReadKitti(const std::string& path) {
  static const char* kFields[12] = {"r00", "r01", "r02", "tx", "r10", "r11",
                                    "r12", "ty",  "r20", "r21", "r22", "tz"};
  Trajectory traj;
  ForEachDataLine(path, [&](std::string_view line, const LineRef& where) {
    const auto tokens = Split(line, /*comma_only=*/false);
    CheckColumns(tokens, 12, false, where, "row-major 3x4 [R|t]");
    Eigen::Matrix<double, 3, 4> M;
    for (int k = 0; k < 12; ++k) M(k / 4, k % 4) = ParseDouble(tokens[k], where, kFields[k], k + 1);
    const Eigen::Matrix3d A = M.leftCols<3>();
    // Nearest rotation in the Frobenius norm: U V^T from the SVD.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
    if (R.determinant() < 0.0 || (R - A).norm() > 1e-2) {
      Fail(where, "fields r00..r22 are not a rotation matrix (off by " +
                      std::to_string((R - A).norm()) + ", det " +
                      std::to_string(A.determinant()) + ")");
    }
    traj.push_back(static_cast<double>(traj.size()), M.col(3), Eigen::Quaterniond(R).normalized());
  });
  CheckNotEmpty(traj, path);
  return traj;
}

Trajectory ReadEurocGroundTruth(const std::string& path) {
  static const char* kFields[8] = {"timestamp", "p_x", "p_y", "p_z", "q_w", "q_x", "q_y", "q_z"};
  Trajectory traj;
  ForEachDataLine(path, [&](std::string_view line, const LineRef& where) {
    const auto tokens = Split(line, /*comma_only=*/true);
    CheckColumns(tokens, 8, true, where, "timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z, ...");
    std::int64_t t_ns = 0;
    const std::string_view ts = tokens[0];
    const auto [ptr, ec] = std::from_chars(ts.data(), ts.data() + ts.size(), t_ns);
    if (ts.empty() || ec != std::errc() || ptr != ts.data() + ts.size()) {
      Fail(where, "field 'timestamp' (column 1): '" + std::string(ts) +
                      "' is not an integer nanosecond timestamp");
    }
    double v[8];
    for (int k = 1; k < 8; ++k) v[k] = ParseDouble(tokens[k], where, kFields[k], k + 1);
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    CheckIncreasing(traj, t_s, where);
    traj.push_back(t_s, Eigen::Vector3d(v[1], v[2], v[3]),
                   UnitQuaternion(v[5], v[6], v[7], /*w=*/v[4], where));
  });
  CheckNotEmpty(traj, path);
  return traj;
}

Trajectory ReadTrajectory(const std::string& path, TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kTum:
      return ReadTum(path);
    case TrajectoryFormat::kKitti:
      return ReadKitti(path);
    case TrajectoryFormat::kEuroc:
      return ReadEurocGroundTruth(path);
  }
  throw std::invalid_argument("unknown trajectory format");
}

void WriteTum(const std::string& path, const Trajectory& trajectory) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open file for writing");
  out << "# timestamp(s) tx ty tz qx qy qz qw\n" << std::fixed << std::setprecision(9);
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const Eigen::Vector3d& p = trajectory.p_w_b[i];
    const Eigen::Quaterniond& q = trajectory.q_w_b[i];
    out << trajectory.t_s[i] << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x()
        << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  out.flush();
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace evaluation
}  // namespace mdevio
