// Ray-cast renderer for World: an undistorted pinhole camera, one ray per (sub)pixel.
// Pixel (x, y) has its centre at integer coordinates (OpenCV convention), so a point with
// camera coordinates X projects to u = fx X.x/X.z + cx exactly where the renderer draws it.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "mdevio/simulator/world.h"

namespace mdevio::sim {

struct PinholeCamera {
  int width = 752;
  int height = 480;
  double fx = 458.654, fy = 457.296, cx = 367.215, cy = 248.375;  // EuRoC cam0 intrinsics
};

struct RenderOptions {
  // s x s rays per pixel, box-averaged: anti-aliases geometric edges. Texture aliasing is
  // handled by trilinear mip-mapping at every s (including 1).
  int supersample = 2;
  double near_m = 0.05;
  int threads = 1;  // rows are split between threads; output does not depend on it
};

struct RenderResult {
  cv::Mat radiance;  // CV_32F, linear, ~[0, 1]
  cv::Mat depth_m;   // CV_32F, z of the hit point in the camera frame, 0 where nothing was hit
};

class Renderer {
 public:
  Renderer(PinholeCamera camera, RenderOptions options);

  // T_w_c: camera in world (camera frame: x right, y down, z forward).
  RenderResult Render(const World& world, const Eigen::Isometry3d& T_w_c) const;

  // Radiance only (used for motion-blur sub-frames); no depth pass.
  cv::Mat RenderRadiance(const World& world, const Eigen::Isometry3d& T_w_c) const;

  // Depth only, at pixel centres.
  cv::Mat RenderDepth(const World& world, const Eigen::Isometry3d& T_w_c) const;

  const PinholeCamera& camera() const { return camera_; }

 private:
  PinholeCamera camera_;
  RenderOptions options_;
};

}  // namespace mdevio::sim
