#include "mdevio/simulator/euroc_trajectory.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace mdevio::sim {
namespace {

struct PoseSample {
  double t;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

std::vector<PoseSample> ReadTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("FitEurocTrajectory: cannot open " + path);
  std::vector<PoseSample> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double v[8];
    for (int i = 0; i < 8; ++i) {
      if (!(ss >> v[i])) {
        static const char* kFields[] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": missing or non-numeric field '" +
                                 kFields[i] + "'");
      }
    }
    PoseSample s{v[0], Eigen::Vector3d(v[1], v[2], v[3]), Eigen::Quaterniond(v[7], v[4], v[5], v[6])};
    const double qn = s.q.norm();
    if (std::abs(qn - 1.0) > 1e-2) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": quaternion is not unit (|q| = " +
                               std::to_string(qn) + ")");
    }
    s.q.normalize();
    if (!out.empty() && !(s.t > out.back().t)) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": timestamps are not increasing");
    }
    out.push_back(s);
  }
  if (out.size() < 10) throw std::runtime_error("FitEurocTrajectory: " + path + " has fewer than 10 poses");
  return out;
}

double Unwrap(double angle, double previous) {
  while (angle - previous > M_PI) angle -= 2 * M_PI;
  while (angle - previous < -M_PI) angle += 2 * M_PI;
  return angle;
}

}  // namespace

std::unique_ptr<ParametricTrajectory> FitEurocTrajectory(const std::string& path,
                                                         const EurocTrajectoryOptions& options,
                                                         EurocFitReport* report) {
  const std::vector<PoseSample> all = ReadTrajectory(path);
  const double t_first = all.front().t + options.start_offset_s;
  const double t_last = options.duration_s > 0 ? t_first + options.duration_s : all.back().t;
  std::vector<double> t, ch[6];
  const Eigen::Matrix3d R_v_b = DefaultMount();
  for (const PoseSample& s : all) {
    if (s.t < t_first || s.t > t_last) continue;
    Eigen::Vector3d ypr = YawPitchRoll(s.q.toRotationMatrix() * R_v_b.transpose());
    if (!t.empty()) {
      ypr[0] = Unwrap(ypr[0], ch[3].back());
      ypr[2] = Unwrap(ypr[2], ch[5].back());
    }
    t.push_back(s.t - t_first);
    for (int i = 0; i < 3; ++i) ch[i].push_back(s.p[i]);
    for (int i = 0; i < 3; ++i) ch[3 + i].push_back(ypr[i]);
  }
  if (t.size() < 10) {
    throw std::runtime_error("FitEurocTrajectory: " + path + ": the requested segment holds fewer than 10 poses");
  }
  ParametricTrajectoryConfig cfg;
  cfg.duration_s = t.back();
  Channel* out[6] = {&cfg.x, &cfg.y, &cfg.z, &cfg.yaw, &cfg.pitch, &cfg.roll};
  for (int i = 0; i < 6; ++i) {
    out[i]->spline = std::make_shared<const UniformBSpline>(
        UniformBSpline::Fit(t, ch[i], options.knot_spacing_s, 5, options.smoothing_weight));
  }
  auto traj = std::make_unique<ParametricTrajectory>(cfg);
  if (report) {
    EurocFitReport r;
    r.samples = static_cast<int>(t.size());
    double sp = 0, sr = 0;
    size_t k = 0;
    for (const PoseSample& s : all) {
      if (s.t < t_first || s.t > t_last) continue;
      const TrajectoryState st = traj->Evaluate(t[k]);
      const double ep = (st.p_w_b - s.p).norm();
      const double er = Eigen::AngleAxisd(st.q_w_b.inverse() * s.q).angle() * 180.0 / M_PI;
      sp += ep * ep;
      sr += er * er;
      r.max_position_m = std::max(r.max_position_m, ep);
      r.max_rotation_deg = std::max(r.max_rotation_deg, er);
      r.max_abs_pitch_deg = std::max(r.max_abs_pitch_deg, std::abs(ch[4][k]) * 180.0 / M_PI);
      ++k;
    }
    r.rms_position_m = std::sqrt(sp / k);
    r.rms_rotation_deg = std::sqrt(sr / k);
    *report = r;
  }
  return traj;
}

}  // namespace mdevio::sim
