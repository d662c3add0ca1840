// TartanAir v1 and TartanGround (TartanAir v2 layout) trajectory folders.
//
// TartanAir v1, <root> = one trajectory (e.g. abandonedfactory/Easy/P000):
//   image_left/NNNNNN_left.png            640x480 RGB
//   depth_left/NNNNNN_left_depth.npy      float32 metres (optional)
//   pose_left.txt                         one "tx ty tz qx qy qz qw" line per frame index, NED
// TartanGround, <root> = Env/Data_{omni,diff,anymal}/P####:
//   image_<cam>/NNNNNN_<cam>.png          640x640 RGB, cam = lcam_front by default
//   depth_<cam>/NNNNNN_<cam>_depth.png    4-channel PNG holding float32 metres (optional)
//   pose_<cam>.txt                        as above, NED
//   imu/{imu_time,acc,gyro}.npy           (optional) seconds, m/s^2, rad/s; imu/cam_time.npy
//   P####_metadata.json                   (optional; checked to parse, otherwise not used)
//
// Frames and units (see docs/datasets.md for the derivation):
//  - The camera frame is the optical frame c (x right, y down, z forward). TartanAir's pose is
//    of a NED-style body n (x forward, y right, z down), so R_n_c = [[0,0,1],[1,0,0],[0,1,0]].
//  - The world frame is z-up by default: W = (x north, y west, z up), R_W_N = diag(1,-1,-1), so
//    gravity is (0,0,-9.81) as everywhere in the project. WorldFrame::kNed keeps the NED world.
//    T_W_c = [R_W_N R_N_n R_n_c | R_W_N t_N].
//  - The body frame of the Sequence is the camera optical frame: T_b_c = I, and the ground truth
//    is T_W_c. IMU samples (TartanGround) are in the NED body axes n, so T_b_i = [R_c_n | 0]
//    (an assumption stated in the docs: TartanAir's IMU is simulated at the camera pose).
//  - Time: TartanAir v1 has no timestamps; t = index / rate_hz (10 Hz). TartanGround uses
//    imu/cam_time.npy (seconds) when present, else the same rule. t_ns is int64 nanoseconds.
#pragma once

#include <string>

#include "mdevio/datasets/sequence.h"

namespace mdevio::datasets {

enum class TartanLayout { kAuto, kTartanAirV1, kTartanGround };
enum class WorldFrame { kZUp, kNed };

struct TartanAirReaderOptions {
  TartanLayout layout = TartanLayout::kAuto;  // kAuto: by which files exist
  std::string v1_side = "left";              // TartanAir v1: "left" or "right"
  std::string camera = "lcam_front";         // TartanGround camera name
  WorldFrame world = WorldFrame::kZUp;
  double rate_hz = 10.0;                     // frame rate when there are no timestamps
  bool require_depth = false;                // every frame must have a depth file
  bool check_all_image_sizes = false;        // the first image is always checked
};

// Intrinsics of the layouts (pinhole, no distortion): v1 640x480 f=320 c=(320,240);
// TartanGround 640x640 f=320 c=(320,320).
CameraCalibration TartanAirV1Camera();
CameraCalibration TartanGroundCamera();

// The fixed change of frame: camera optical pose in the chosen world from a TartanAir NED pose.
Eigen::Isometry3d TartanNedPoseToCamera(const Eigen::Vector3d& t_ned,
                                        const Eigen::Quaterniond& q_ned_body, WorldFrame world);

// Throws DatasetError naming file, line and field on anything malformed: missing folders or
// pose file, pose rows that are not 7 numbers, a non-unit quaternion, an image index beyond
// the pose file, unparsable file names, npy files of the wrong dtype or shape, IMU arrays of
// mismatched lengths or non-increasing times, images of the wrong size.
Sequence ReadTartanAir(const std::string& root, const TartanAirReaderOptions& options = {});

}  // namespace mdevio::datasets
