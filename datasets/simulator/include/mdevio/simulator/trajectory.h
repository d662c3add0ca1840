// A body trajectory in continuous time with exact derivatives, the input of the IMU
// simulator and of the renderer. Body frame = IMU frame; world z up.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mdevio::sim {

struct TrajectoryState {
  double t_s = 0;
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();  // d p_w_b / dt
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();  // d v_w / dt (kinematic, without gravity)
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_b = Eigen::Vector3d::Zero();  // body angular velocity: dR/dt = R [w_b]x
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual TrajectoryState Evaluate(double t_s) const = 0;
  // Valid on [0, duration_s()].
  virtual double duration_s() const = 0;
};

}  // namespace mdevio::sim
