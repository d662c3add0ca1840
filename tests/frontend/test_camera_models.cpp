// Camera models: round trips over the whole image, distortion against OpenCV's own projection
// (an independent implementation), failure flags, and config validation.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/equidistant_camera.h"
#include "mdevio/frontend/pinhole_radtan_camera.h"

namespace mdevio {
namespace {

// EuRoC cam0 (sensor.yaml of every EuRoC sequence).
CameraConfig EurocCam0() {
  CameraConfig c;
  c.model = "radial-tangential";
  c.width = 752;
  c.height = 480;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  c.source = "euroc/cam0/sensor.yaml";
  return c;
}

// A typical wide fisheye (TUM-VI-like 512x512, ~190 deg diagonal): its image corners are beyond
// 90 degrees from the optical axis.
CameraConfig Fisheye() {
  CameraConfig c;
  c.model = "equidistant";
  c.width = 512;
  c.height = 512;
  c.fx = 190.978;
  c.fy = 190.973;
  c.cx = 254.932;
  c.cy = 256.897;
  c.distortion = {0.0034823, 0.000715034, -0.00205343, 0.000202937};
  return c;
}

// Grid over the whole image, edges included.
std::vector<Eigen::Vector2d> PixelGrid(int width, int height, int step) {
  std::vector<Eigen::Vector2d> g;
  for (int v = 0;; v += step) {
    const int vv = std::min(v, height - 1);
    for (int u = 0;; u += step) {
      const int uu = std::min(u, width - 1);
      g.emplace_back(uu, vv);
      if (uu == width - 1) break;
    }
    if (vv == height - 1) break;
  }
  return g;
}

TEST(PinholeRadtanCamera, ProjectLiftRoundTripOverWholeEurocImage) {
  const auto cam = CreateCameraModel(EurocCam0());
  double max_err = 0.0;
  const auto grid = PixelGrid(752, 480, 4);
  for (const Eigen::Vector2d& p : grid) {
    Eigen::Vector2d xy, back;
    ASSERT_TRUE(cam->LiftToPlane(p, &xy)) << "pixel " << p.transpose();
    ASSERT_TRUE(cam->Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0) * 3.7, &back));
    max_err = std::max(max_err, (back - p).norm());
    Eigen::Vector3d ray;
    ASSERT_TRUE(cam->LiftToRay(p, &ray));
    EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
  }
  EXPECT_LT(max_err, 1e-6) << "over " << grid.size() << " pixels";
}

TEST(PinholeRadtanCamera, DistortionMatchesOpenCvProjectPoints) {
  const CameraConfig c = EurocCam0();
  const auto cam = CreateCameraModel(c);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.9, 0.9), uy(-0.6, 0.6), uz(0.5, 20.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 500; ++i) {
    const double z = uz(rng);
    pts.emplace_back(ux(rng) * z, uy(rng) * z, z);
  }
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, c.distortion, ref);
  double max_err = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d px;
    ASSERT_TRUE(cam->Project(Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z), &px));
    max_err = std::max(max_err, (px - Eigen::Vector2d(ref[i].x, ref[i].y)).norm());
  }
  EXPECT_LT(max_err, 1e-9);
}

TEST(PinholeRadtanCamera, DistortJacobianMatchesNumeric) {
  const PinholeRadtanCamera cam(EurocCam0());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d xy(u(rng), 0.7 * u(rng));
    Eigen::Matrix2d J;
    cam.Distort(xy, &J);
    const double h = 1e-6;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[k] = h;
      const Eigen::Vector2d num = (cam.Distort(xy + d) - cam.Distort(xy - d)) / (2 * h);
      EXPECT_LT((J.col(k) - num).norm(), 1e-8);
    }
  }
}

TEST(PinholeRadtanCamera, FailureFlagBeyondInvertibleRadius) {
  // Strong barrel distortion folds over at r^2 = 1 / (3 * 0.5): r_d peaks at 0.544.
  CameraConfig c = EurocCam0();
  c.distortion = {-0.5, 0.0, 0.0, 0.0};
  const PinholeRadtanCamera cam(c);
  EXPECT_NEAR(cam.max_radius2(), 1.0 / 1.5, 1e-15);
  Eigen::Vector2d xy, px;
  // r_d = 0.6 has no preimage.
  EXPECT_FALSE(cam.LiftToPlane(Eigen::Vector2d(c.cx + 0.6 * c.fx, c.cy), &xy));
  // r_d = 0.5 has one inside the invertible radius, and the round trip holds.
  ASSERT_TRUE(cam.LiftToPlane(Eigen::Vector2d(c.cx + 0.5 * c.fx, c.cy), &xy));
  EXPECT_LT(xy.squaredNorm(), cam.max_radius2());
  ASSERT_TRUE(cam.Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0), &px));
  EXPECT_NEAR(px.x(), c.cx + 0.5 * c.fx, 1e-6);
  // Projection beyond the fold, and behind the camera, is refused.
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.9, 0.0, 1.0), &px));
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.1, 0.0, -1.0), &px));
  EXPECT_FALSE(cam.LiftToPlane(Eigen::Vector2d(NAN, 3.0), &xy));
}

TEST(EquidistantCamera, ProjectLiftRoundTripOverWholeFisheyeImage) {
  const auto cam = CreateCameraModel(Fisheye());
  double max_err = 0.0, max_angle = 0.0;
  int beyond_90 = 0;
  const auto grid = PixelGrid(512, 512, 4);
  for (const Eigen::Vector2d& p : grid) {
    Eigen::Vector3d ray;
    ASSERT_TRUE(cam->LiftToRay(p, &ray)) << "pixel " << p.transpose();
    EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
    Eigen::Vector2d back;
    ASSERT_TRUE(cam->Project(ray * 2.5, &back));
    max_err = std::max(max_err, (back - p).norm());
    max_angle = std::max(max_angle, std::acos(std::min(1.0, ray.z())));
    Eigen::Vector2d xy;
    if (ray.z() <= 0.0) {
      ++beyond_90;
      EXPECT_FALSE(cam->LiftToPlane(p, &xy)) << "no plane point beyond 90 deg";
    }
  }
  EXPECT_LT(max_err, 1e-6);
  EXPECT_GT(beyond_90, 0) << "the grid should reach beyond 90 degrees; max angle " << max_angle;
}

TEST(EquidistantCamera, DistortionMatchesOpenCvFisheyeProjectPoints) {
  const CameraConfig c = Fisheye();
  const auto cam = CreateCameraModel(c);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ua(0.0, 1.45), uphi(-M_PI, M_PI), ud(0.3, 30.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 500; ++i) {
    const double a = ua(rng), phi = uphi(rng), d = ud(rng);
    pts.emplace_back(d * std::sin(a) * std::cos(phi), d * std::sin(a) * std::sin(phi), d * std::cos(a));
  }
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const cv::Vec4d D(c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3]);
  std::vector<cv::Point2d> ref;
  cv::fisheye::projectPoints(pts, ref, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  double max_err = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d px;
    ASSERT_TRUE(cam->Project(Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z), &px));
    max_err = std::max(max_err, (px - Eigen::Vector2d(ref[i].x, ref[i].y)).norm());
  }
  EXPECT_LT(max_err, 1e-8);
}

TEST(EquidistantCamera, LiftRecoversRayAndFlagsNonInvertibleRegion) {
  const auto cam = CreateCameraModel(Fisheye());
  Eigen::Vector2d px;
  for (double a : {0.0, 1e-9, 0.3, 1.2, 1.6, 1.8}) {
    const Eigen::Vector3d ray(std::sin(a) * 0.6, std::sin(a) * -0.8, std::cos(a));
    ASSERT_TRUE(cam->Project(ray, &px));
    Eigen::Vector3d back;
    ASSERT_TRUE(cam->LiftToRay(px, &back));
    EXPECT_LT((back - ray).norm(), 1e-10) << "angle " << a;
  }
  // d(theta_d)/d(theta) = 1 - 0.9 theta^2 vanishes at theta = 1/sqrt(0.9).
  CameraConfig c = Fisheye();
  c.distortion = {-0.3, 0.0, 0.0, 0.0};
  const EquidistantCamera strong(c);
  EXPECT_NEAR(strong.max_theta(), 1.0 / std::sqrt(0.9), 1e-9);
  const double theta_d_max = strong.DistortAngle(strong.max_theta());
  Eigen::Vector3d ray;
  EXPECT_FALSE(strong.LiftToRay(Eigen::Vector2d(c.cx + 1.01 * theta_d_max * c.fx, c.cy), &ray));
  EXPECT_TRUE(strong.LiftToRay(Eigen::Vector2d(c.cx + 0.99 * theta_d_max * c.fx, c.cy), &ray));
  EXPECT_FALSE(strong.Project(Eigen::Vector3d(std::tan(1.1), 0.0, 1.0), &px));
}

void ExpectInvalid(const CameraConfig& c, const std::string& needle) {
  try {
    CreateCameraModel(c);
    ADD_FAILURE() << "expected std::invalid_argument mentioning " << needle;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CameraConfig, ValidateNamesSourceAndField) {
  CameraConfig c = EurocCam0();
  c.fx = 0.0;
  ExpectInvalid(c, "'fx'");
  ExpectInvalid(c, "euroc/cam0/sensor.yaml");
  c = EurocCam0();
  c.fy = NAN;
  ExpectInvalid(c, "'fy'");
  c = EurocCam0();
  c.height = 0;
  ExpectInvalid(c, "'height'");
  c = EurocCam0();
  c.distortion.pop_back();
  ExpectInvalid(c, "'distortion'");
  c = EurocCam0();
  c.distortion[2] = INFINITY;
  ExpectInvalid(c, "'distortion[2]'");
  c = EurocCam0();
  c.model = "omni";
  ExpectInvalid(c, "'model'");
  c = Fisheye();
  c.distortion.clear();
  ExpectInvalid(c, "'distortion'");
  // A plain pinhole needs no distortion values and is the identity distortion.
  c = EurocCam0();
  c.model = "pinhole";
  c.distortion.clear();
  const auto cam = CreateCameraModel(c);
  Eigen::Vector2d px;
  ASSERT_TRUE(cam->Project(Eigen::Vector3d(0.2, -0.1, 1.0), &px));
  EXPECT_NEAR(px.x(), c.cx + 0.2 * c.fx, 1e-12);
  EXPECT_NEAR(px.y(), c.cy - 0.1 * c.fy, 1e-12);
}

}  // namespace
}  // namespace mdevio
