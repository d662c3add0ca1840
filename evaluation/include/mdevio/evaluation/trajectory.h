#pragma once
// A timed sequence of body poses T_w_b, the one trajectory type of the evaluation library.
//
// Time is double seconds (t_s), as in TUM files and evo. EuRoC nanosecond stamps are converted on
// reading; at 1.4e9 s a double resolves ~0.24 us, far below any association tolerance we use.

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

namespace mdevio {
namespace evaluation {

struct Trajectory {
  std::vector<double> t_s;  // strictly increasing
  std::vector<Eigen::Vector3d> p_w_b;
  std::vector<Eigen::Quaterniond, Eigen::aligned_allocator<Eigen::Quaterniond>> q_w_b;  // unit

  std::size_t size() const { return t_s.size(); }
  bool empty() const { return t_s.empty(); }

  void push_back(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    t_s.push_back(t);
    p_w_b.push_back(p);
    q_w_b.push_back(q);
  }

  Eigen::Isometry3d Pose(std::size_t i) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_w_b[i].toRotationMatrix();
    T.translation() = p_w_b[i];
    return T;
  }

  // Duration between first and last pose; 0 for fewer than two poses.
  double DurationS() const { return size() < 2 ? 0.0 : t_s.back() - t_s.front(); }

  // Accumulated path length from pose 0 to each pose (same size as the trajectory).
  std::vector<double> PathLengthsM() const {
    std::vector<double> d(size(), 0.0);
    for (std::size_t i = 1; i < size(); ++i) d[i] = d[i - 1] + (p_w_b[i] - p_w_b[i - 1]).norm();
    return d;
  }
};

}  // namespace evaluation
}  // namespace mdevio
