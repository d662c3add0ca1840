// Sequences into the estimator's frames: the IMU frame is the body of the estimator, so a
// dataset whose body is elsewhere (TartanGround: the camera) gets T_i_c = T_b_i^-1 T_b_c, and
// poses go back with T_w_b = T_w_i T_i_b.
#include "vio_input.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mdevio/datasets/euroc_reader.h"

namespace mdevio::vio {
namespace {

Eigen::Isometry3d Pose(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = p;
  return T;
}

datasets::Sequence Synthetic() {
  datasets::Sequence s;
  s.name = "synthetic";
  s.camera.T_b_c = Pose({0, 0, 1}, 0.3, {0.1, 0.0, 0.02});
  s.imu.T_b_i = Pose({1, 2, 3}, 0.7, {-0.05, 0.2, 0.1});
  for (int k = 0; k < 5; ++k) s.frames.push_back({k * 50000000LL, "", ""});
  for (int k = 0; k < 60; ++k)
    s.imu_records.push_back({k * 5000000LL, Eigen::Vector3d(0.1 * k, 0, 9.8),
                             Eigen::Vector3d(0, 0.01 * k, 0)});
  return s;
}

TEST(VioInput, ExpressesTheCameraInTheImuFrameAndKeepsTheSamples) {
  const datasets::Sequence s = Synthetic();
  const VioInput in = InputFromSequence(s);
  // T_i_c maps camera points to IMU coordinates: the same as body -> IMU after camera -> body.
  const Eigen::Vector3d p_c(0.3, -0.2, 2.0);
  const Eigen::Vector3d p_b = s.camera.T_b_c * p_c;
  EXPECT_LT((in.camera.T_b_c * p_c - s.imu.T_b_i.inverse() * p_b).norm(), 1e-12);
  // A world pose of the IMU, converted to the body with T_i_b, matches T_w_b = T_w_i T_b_i^-1.
  const Eigen::Isometry3d T_w_b = Pose({0, 1, 1}, 1.1, {3, 2, 1});
  const Eigen::Isometry3d T_w_i = T_w_b * s.imu.T_b_i;
  EXPECT_LT(((T_w_i * in.T_i_b).matrix() - T_w_b.matrix()).norm(), 1e-12);
  ASSERT_EQ(in.imu_samples.size(), s.imu_records.size());
  EXPECT_EQ(in.imu_samples[7].t_ns, s.imu_records[7].t_ns);
  EXPECT_EQ(in.imu_samples[7].acc, s.imu_records[7].acc);  // measured in i: used as they are
  EXPECT_EQ(in.imu_samples[7].gyr, s.imu_records[7].gyr);
  EXPECT_EQ(in.frame_t_ns.size(), 5u);
}

void ExpectError(datasets::Sequence s, const std::string& needle) {
  try {
    InputFromSequence(std::move(s));
    FAIL() << "no error; expected " << needle;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'synthetic'"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(VioInput, BadSequencesAreErrorsNamingTheField) {
  datasets::Sequence s = Synthetic();
  s.imu_records.clear();
  ExpectError(s, "no IMU samples");
  s = Synthetic();
  s.imu_records[3].acc.y() = NAN;
  ExpectError(s, "IMU sample 3");
  s = Synthetic();
  s.imu_records[4].t_ns = s.imu_records[3].t_ns;
  ExpectError(s, "IMU sample 4");
  s = Synthetic();
  s.frames.clear();
  ExpectError(s, "no image frames");
  s = Synthetic();
  s.frames[2].t_ns = s.frames[1].t_ns - 1;
  ExpectError(s, "frame 2");
  s = Synthetic();
  s.imu.T_b_i.linear() *= 1.1;
  ExpectError(s, "imu.T_b_i");
}

TEST(VioInput, RealEurocFilesHaveTheImuAsBody) {
  const std::string root = std::string(MDEVIO_SHARED_DATA) + "/euroc_micro";
  if (!std::filesystem::exists(root + "/mav0")) GTEST_SKIP() << "no reference data at " << root;
  const datasets::Sequence s = datasets::ReadEuroc(root);
  const VioInput in = InputFromSequence(s);
  EXPECT_LT((in.T_i_b.matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-9);
  EXPECT_LT((in.camera.T_b_c.matrix() - s.camera.T_b_c.matrix()).norm(), 1e-12);
  EXPECT_EQ(in.frame_t_ns.size(), s.frames.size());
  const cv::Mat first = in.image(0);
  EXPECT_EQ(first.cols, 752);
  EXPECT_EQ(first.rows, 480);
}

}  // namespace
}  // namespace mdevio::vio
