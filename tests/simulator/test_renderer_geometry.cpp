// Geometry of the renderer: the depth map holds the depth of known scene points at their
// projections, occluders win, and a small marker is drawn where the pinhole model projects it.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mdevio/simulator/procedural_textures.h"
#include "mdevio/simulator/renderer.h"
#include "mdevio/simulator/world.h"

namespace mdevio::sim {
namespace {

using Eigen::Vector3d;

int AddFlat(World& w, float value) {
  return w.AddTexture(Texture(cv::Mat(8, 8, CV_32F, cv::Scalar(value)), TextureWrap::kRepeat));
}

// A closed box room [0, 6] x [0, 5] x [0, 3] without clutter: from inside, every wall point in
// front of the camera is visible.
World BoxRoom() {
  World w;
  const int tex = w.AddTexture(Texture(FractalNoise(64, 4, 3, 0.5, 3), TextureWrap::kRepeat));
  const Vector3d ex = Vector3d::UnitX(), ey = Vector3d::UnitY(), ez = Vector3d::UnitZ();
  w.AddRect(Vector3d(0, 0, 0), ex, ey, 6, 5, tex, 0.01);
  w.AddRect(Vector3d(0, 0, 3), ex, ey, 6, 5, tex, 0.01);
  w.AddRect(Vector3d(0, 0, 0), ex, ez, 6, 3, tex, 0.01);
  w.AddRect(Vector3d(0, 5, 0), ex, ez, 6, 3, tex, 0.01);
  w.AddRect(Vector3d(0, 0, 0), ey, ez, 5, 3, tex, 0.01);
  w.AddRect(Vector3d(6, 0, 0), ey, ez, 5, 3, tex, 0.01);
  return w;
}

Eigen::Isometry3d RandomCameraPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Vector3d(3 + 1.5 * u(rng), 2.5 + 1.2 * u(rng), 1.5 + 0.6 * u(rng));
  T.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
  return T;
}

// Inverse depth is affine in pixel coordinates on a plane, so bilinear interpolation of 1/z
// between pixel centres on one face gives the exact depth at any sub-pixel position.
bool InterpolateDepth(const cv::Mat& depth, double u, double v, double* z) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) return false;
  const double ax = u - x0, ay = v - y0;
  double inv = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const float d = depth.at<float>(y0 + dy, x0 + dx);
      if (!(d > 0)) return false;
      inv += (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay) / d;
    }
  *z = 1.0 / inv;
  return true;
}

TEST(RendererGeometry, DepthAtProjectionOfScenePointsEqualsTheirDepth) {
  const World world = BoxRoom();
  const PinholeCamera cam;
  const Renderer renderer(cam, RenderOptions{});
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int checked = 0;
  double max_rel = 0;
  for (int pose = 0; pose < 10; ++pose) {
    const Eigen::Isometry3d T_w_c = RandomCameraPose(rng);
    const cv::Mat depth = renderer.RenderDepth(world, T_w_c);
    for (int i = 0; i < 1000; ++i) {
      const Face& f = world.faces()[static_cast<size_t>(u01(rng) * 6) % 6];
      // Stay 5 cm inside the face, so the 2x2 pixel neighbourhood lies on the same face.
      const Vector3d p_w = f.origin + (0.05 + (f.size_u - 0.1) * u01(rng)) * f.axis_u +
                           (0.05 + (f.size_v - 0.1) * u01(rng)) * f.axis_v;
      const Vector3d p_c = T_w_c.inverse() * p_w;
      if (p_c.z() < 0.3) continue;
      const double u = cam.fx * p_c.x() / p_c.z() + cam.cx, v = cam.fy * p_c.y() / p_c.z() + cam.cy;
      double z = 0;
      if (!InterpolateDepth(depth, u, v, &z)) continue;
      max_rel = std::max(max_rel, std::abs(z - p_c.z()) / p_c.z());
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  // float32 storage: ~1e-7 relative; 1e-5 leaves room for the interpolation's rounding.
  EXPECT_LT(max_rel, 1e-5) << "over " << checked << " points";
}

TEST(RendererGeometry, NearestSurfaceWinsAndOccludedPointsAreHidden) {
  World world = BoxRoom();
  const int tex = AddFlat(world, 0.5f);
  world.AddBox(Vector3d(4.0, 2.0, 1.0), Vector3d(4.4, 3.0, 2.0), tex, 0.01);  // in front of wall x = 6
  const PinholeCamera cam;
  const Renderer renderer(cam, RenderOptions{});
  Eigen::Isometry3d T_w_c = Eigen::Isometry3d::Identity();
  T_w_c.translation() = Vector3d(1.0, 2.5, 1.5);
  // Camera z along world +x, camera x along world -y, camera y along world -z.
  T_w_c.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const cv::Mat depth = renderer.RenderDepth(world, T_w_c);
  // Centre ray hits the box face x = 4.0 at depth 3.0, not the wall at 5.0.
  double z = 0;
  ASSERT_TRUE(InterpolateDepth(depth, cam.cx, cam.cy, &z));
  EXPECT_NEAR(z, 3.0, 3e-5);
  // A wall point behind the box: its projection shows the box (smaller depth).
  const Vector3d behind_c = T_w_c.inverse() * Vector3d(6.0, 2.6, 1.6);
  const double u = cam.fx * behind_c.x() / behind_c.z() + cam.cx, v = cam.fy * behind_c.y() / behind_c.z() + cam.cy;
  ASSERT_TRUE(InterpolateDepth(depth, u, v, &z));
  EXPECT_NEAR(z, 3.0, 3e-5);
  EXPECT_LT(z, behind_c.z() - 1.0);
  // Beside the box the wall is visible at its own depth.
  const Vector3d side_c = T_w_c.inverse() * Vector3d(6.0, 1.0, 1.5);
  ASSERT_TRUE(InterpolateDepth(depth, cam.fx * side_c.x() / side_c.z() + cam.cx,
                               cam.fy * side_c.y() / side_c.z() + cam.cy, &z));
  EXPECT_NEAR(z, side_c.z(), 5e-5);
}

// A white square marker on a black wall. The pinhole maps the square onto the quadrilateral of
// its projected corners, so the intensity centroid of the image must equal that polygon's
// centroid (exact, shoelace formula); what remains is sampling error of the edges, which
// shrinks with supersampling. A half-pixel convention error would show as a common bias.
void CheckMarker(int supersample, double rms_tolerance_px, double bias_tolerance_px) {
  std::mt19937_64 rng(7 + supersample);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const PinholeCamera cam;
  RenderOptions ro;
  ro.supersample = supersample;
  const Renderer renderer(cam, ro);
  double sum_sq = 0;
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();
  int n = 0;
  for (int trial = 0; trial < 12; ++trial) {
    World world(LightingOptions{Vector3d::UnitZ(), 1.0});  // ambient only: shade = albedo
    const int black = AddFlat(world, 0.0f), white = AddFlat(world, 1.0f);
    world.sky = 0.0f;
    const double h = 0.05;  // half side [m]: ~20 px at 2 m
    const Vector3d centre(5.0, 2.0 + 0.5 * u(rng), 1.5 + 0.5 * u(rng));
    world.AddRect(Vector3d(5.0, -5, -5), Vector3d::UnitY(), Vector3d::UnitZ(), 20, 20, black, 0.01);
    const Vector3d corner0 = centre + Vector3d(-0.001, -h, -h);
    world.AddRect(corner0, Vector3d::UnitY(), Vector3d::UnitZ(), 2 * h, 2 * h, white, 0.01);
    Eigen::Isometry3d T_w_c = Eigen::Isometry3d::Identity();
    T_w_c.translation() = Vector3d(3.0 + 0.3 * u(rng), 2.0 + 0.3 * u(rng), 1.5 + 0.3 * u(rng));
    Eigen::Matrix3d R;
    R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    const Eigen::Matrix3d tilt =
        Eigen::AngleAxisd(0.3, Vector3d(u(rng), u(rng), 0.3 * u(rng)).normalized()).toRotationMatrix();
    T_w_c.linear() = R * tilt;
    Eigen::Vector2d q[4];
    const Vector3d off[4] = {Vector3d(0, 0, 0), Vector3d(0, 2 * h, 0), Vector3d(0, 2 * h, 2 * h), Vector3d(0, 0, 2 * h)};
    bool inside = true;
    for (int i = 0; i < 4; ++i) {
      const Vector3d p = T_w_c.inverse() * (corner0 + off[i]);
      q[i] = Eigen::Vector2d(cam.fx * p.x() / p.z() + cam.cx, cam.fy * p.y() / p.z() + cam.cy);
      inside = inside && q[i].x() > 5 && q[i].y() > 5 && q[i].x() < cam.width - 5 && q[i].y() < cam.height - 5;
    }
    if (!inside) continue;
    double area2 = 0, cu = 0, cv = 0;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d& a = q[i];
      const Eigen::Vector2d& b = q[(i + 1) % 4];
      const double cross = a.x() * b.y() - b.x() * a.y();
      area2 += cross;
      cu += (a.x() + b.x()) * cross;
      cv += (a.y() + b.y()) * cross;
    }
    const Eigen::Vector2d expected(cu / (3 * area2), cv / (3 * area2));
    const cv::Mat img = renderer.RenderRadiance(world, T_w_c);
    double sum = 0, su = 0, sv = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const double w = img.at<float>(y, x);
        sum += w;
        su += w * x;
        sv += w * y;
      }
    ASSERT_NEAR(sum, 0.5 * std::abs(area2), 0.05 * std::abs(area2)) << "marker area in pixels";
    const Eigen::Vector2d err = Eigen::Vector2d(su / sum, sv / sum) - expected;
    sum_sq += err.squaredNorm();
    bias += err;
    ++n;
  }
  ASSERT_GE(n, 6);
  EXPECT_LT(std::sqrt(sum_sq / n), rms_tolerance_px) << "supersample " << supersample;
  EXPECT_LT((bias / n).norm(), bias_tolerance_px) << "supersample " << supersample;
}

// Error of 12 random markers for 1 / 2 / 4 rays, measured: worst 0.29 / 0.11 / 0.03 px, RMS 0.15 /
// 0.050 / 0.011 px, mean (bias) 0.047 / 0.023 / 0.003 px. The worst of 12 was the check (bounds
// 0.4 / 0.12 / 0.06) and failed for 16 of seeds 0-39: edges nearly on the pixel grid shift a
// whole row at once, a heavy tail (worst of 12 up to 0.46 / 0.19 / 0.08 over seeds 0-39). The
// check is on the RMS, with bounds 1.5x and more the worst RMS of seeds 0-39 (0.18 / 0.076 /
// 0.034 px; worst bias 0.066 / 0.029 / 0.013 px, against 0.1 / 0.04 / 0.02).
TEST(RendererGeometry, MarkerIsDrawnWhereItProjectsOneRayPerPixel) { CheckMarker(1, 0.27, 0.1); }
TEST(RendererGeometry, MarkerIsDrawnWhereItProjectsSupersampled) { CheckMarker(2, 0.12, 0.04); }
TEST(RendererGeometry, MarkerIsDrawnWhereItProjectsSupersampled4) { CheckMarker(4, 0.06, 0.02); }

TEST(RendererGeometry, ThreadsDoNotChangeTheImage) {
  const World world = BoxRoom();
  std::mt19937_64 rng(5);
  const Eigen::Isometry3d T = RandomCameraPose(rng);
  RenderOptions one, two;
  two.threads = 2;
  const cv::Mat a = Renderer(PinholeCamera{}, one).RenderRadiance(world, T);
  const cv::Mat b = Renderer(PinholeCamera{}, two).RenderRadiance(world, T);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(RendererGeometry, RejectsBadConfiguration) {
  PinholeCamera bad;
  bad.fx = 0;
  EXPECT_THROW(Renderer(bad, RenderOptions{}), std::invalid_argument);
  RenderOptions ro;
  ro.supersample = 0;
  EXPECT_THROW(Renderer(PinholeCamera{}, ro), std::invalid_argument);
  World w;
  EXPECT_THROW(w.AddRect(Vector3d::Zero(), Vector3d::UnitX(), Vector3d::UnitY(), 1, 1, 0, 0.01),
               std::invalid_argument);  // no texture 0 yet
}

}  // namespace
}  // namespace mdevio::sim
