// Everything that defines one simulated sequence: world, trajectory, camera, sensor, IMU.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "mdevio/simulator/image_sensor.h"
#include "mdevio/simulator/imu_simulator.h"
#include "mdevio/simulator/renderer.h"
#include "mdevio/simulator/trajectory.h"
#include "mdevio/simulator/world.h"

namespace mdevio::sim {

// The real EuRoC cam0 T_BS (camera in body), so the extrinsic is not the identity.
Eigen::Isometry3d EurocCam0Extrinsic();

struct Scenario {
  std::string name = "custom";
  std::string description;
  std::shared_ptr<const World> world;
  std::shared_ptr<const Trajectory> trajectory;
  PinholeCamera camera;
  double camera_rate_hz = 20.0;  // must divide imu.rate_hz: frames fall on IMU samples
  Eigen::Isometry3d T_b_c = EurocCam0Extrinsic();
  RenderOptions render;
  SensorOptions sensor;
  ImuOptions imu;
  uint64_t seed = 1;  // image noise and depth networks (the IMU has its own seed in imu)
  int64_t start_ns = 1'000'000'000'000'000'000;  // timestamp of t = 0 (EuRoC-like epoch ns)
};

}  // namespace mdevio::sim
