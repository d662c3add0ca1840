// Trajectories built from six scalar channels (x, y, z, yaw, pitch, roll), each a sum of a
// B-spline, a linear term and sinusoids under a smooth envelope: every derivative is exact.
// Orientation: R_w_b = Rz(yaw) Ry(pitch) Rx(roll) * R_v_b, where the "vehicle" frame v is
// x forward, y left, z up, and R_v_b is a fixed mount. The default mount turns the body so
// that the EuRoC camera (optical axis ~ body z, image down ~ -body x) looks along vehicle x,
// which is how the EuRoC MAV carries it (body x up).
#pragma once

#include <memory>
#include <vector>

#include "mdevio/simulator/trajectory.h"
#include "mdevio/simulator/uniform_bspline.h"

namespace mdevio::sim {

struct Sinusoid {
  double amplitude = 0;
  double freq_hz = 0;
  double phase_rad = 0;
};

// e(t) = level0 + (1 - level0) S((t - t_begin) / (t_end - t_begin)), S the quintic smoothstep:
// scales the sinusoids, e.g. for a start with little excitation.
struct Envelope {
  double level0 = 1.0;
  double t_begin_s = 0;
  double t_end_s = 0;
};

struct Channel {
  double offset = 0;
  double rate = 0;  // per second
  std::vector<Sinusoid> sinusoids;
  Envelope envelope;
  std::shared_ptr<const UniformBSpline> spline;  // optional

  // f, f', f'' at t.
  void Evaluate(double t_s, double* f, double* d1, double* d2) const;
};

// Body axes expressed in the vehicle frame, for the EuRoC camera mount described above.
Eigen::Matrix3d DefaultMount();

struct ParametricTrajectoryConfig {
  Channel x, y, z, yaw, pitch, roll;
  // Adds atan2(dy/dt, dx/dt) to yaw: a ground vehicle looks where it drives.
  bool yaw_from_velocity = false;
  Eigen::Matrix3d R_v_b = DefaultMount();
  double duration_s = 10.0;
};

class ParametricTrajectory : public Trajectory {
 public:
  explicit ParametricTrajectory(ParametricTrajectoryConfig config);
  TrajectoryState Evaluate(double t_s) const override;
  double duration_s() const override { return config_.duration_s; }
  const ParametricTrajectoryConfig& config() const { return config_; }

 private:
  ParametricTrajectoryConfig config_;
};

// ZYX Euler angles of a rotation (yaw about z, then pitch about y, then roll about x).
Eigen::Vector3d YawPitchRoll(const Eigen::Matrix3d& R);

}  // namespace mdevio::sim
