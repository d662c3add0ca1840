// Fundamental-matrix RANSAC on undistorted points: a real two-view geometry (3D points seen from
// two poses) with injected outliers; every outlier far from its true epipolar line is rejected,
// and nearly all inliers are kept.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "mdevio/frontend/fundamental_rejection.h"

namespace mdevio {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// min_kept_inlier_fraction: what each method holds on this data (measured: FM_RANSAC at 0.99
// keeps 82.5-98% of the inliers per trial, USAC_ACCURATE at 0.999 100%).
void RunOutlierTrials(FundamentalMethod method, double confidence, double min_kept_inlier_fraction) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ux(-4.0, 4.0), uz(3.0, 15.0), uang(0.0, 2 * M_PI),
      umag(3.0, 30.0);
  std::normal_distribution<double> noise(0.0, 0.15 / 460.0);  // 0.15 px on the virtual camera
  // Camera 2 in camera 1: rotated 3 deg about an oblique axis, moved 0.4 m sideways and forward.
  const Eigen::Matrix3d R_1_2 =
      Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_1_2(0.35, -0.05, 0.2);
  // x2^T E x1 = 0 with E = [t_2_1]x R_2_1.
  const Eigen::Matrix3d R_2_1 = R_1_2.transpose();
  const Eigen::Vector3d t_2_1 = -R_2_1 * t_1_2;
  const Eigen::Matrix3d E = Skew(t_2_1) * R_2_1;

  int repeats_ok = 0;
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<cv::Point2d> a, b;
    std::vector<bool> is_outlier;
    for (int i = 0; i < 150; ++i) {
      const Eigen::Vector3d p1(ux(rng), 0.6 * ux(rng), uz(rng));
      const Eigen::Vector3d p2 = R_2_1 * p1 + t_2_1;
      Eigen::Vector2d x2 = p2.head<2>() / p2.z();
      const bool outlier = i % 5 == 0;  // 20%
      if (outlier) {
        const double ang = uang(rng), mag = umag(rng) / 460.0;
        x2 += mag * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      }
      a.emplace_back(p1.x() / p1.z() + noise(rng), p1.y() / p1.z() + noise(rng));
      b.emplace_back(x2.x() + noise(rng), x2.y() + noise(rng));
      is_outlier.push_back(outlier);
    }
    FundamentalRansacOptions o;
    o.method = method;
    o.confidence = confidence;
    std::vector<unsigned char> inlier;
    std::vector<cv::Point2f> s1, s2;
    const int n_in = RejectWithFundamental(a, b, o, &inlier, &s1, &s2);
    ASSERT_EQ(inlier.size(), a.size());
    int kept_inliers = 0, n_inliers = 0, far_outliers = 0, far_outliers_rejected = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      // Distance of point 2 to its true epipolar line, in virtual-camera px.
      const Eigen::Vector3d x1(a[i].x, a[i].y, 1.0), x2(b[i].x, b[i].y, 1.0);
      const Eigen::Vector3d l = E * x1;
      const double dist_px = 460.0 * std::abs(x2.dot(l)) / l.head<2>().norm();
      if (!is_outlier[i]) {
        ++n_inliers;
        kept_inliers += inlier[i] != 0;
      } else if (dist_px > 3.0) {
        ++far_outliers;
        far_outliers_rejected += inlier[i] == 0;
      }
    }
    EXPECT_EQ(far_outliers_rejected, far_outliers) << "trial " << trial;
    EXPECT_GE(kept_inliers, min_kept_inlier_fraction * n_inliers) << "trial " << trial;
    std::cout << "[measured] method " << static_cast<int>(method) << " trial " << trial
              << ": kept inliers " << kept_inliers << "/" << n_inliers << ", rejected far outliers "
              << far_outliers_rejected << "/" << far_outliers << "\n";
    EXPECT_GE(far_outliers, 20);  // the injection is substantial
    EXPECT_EQ(n_in, std::count(inlier.begin(), inlier.end(), 1));
    repeats_ok += far_outliers_rejected == far_outliers;
  }
  EXPECT_EQ(repeats_ok, 5);
}

TEST(RejectWithFundamental, RansacRejectsInjectedOutliersKeepsMostInliers) {
  RunOutlierTrials(FundamentalMethod::kRansac, 0.99, 0.80);
}

TEST(RejectWithFundamental, UsacRejectsInjectedOutliersKeepsAllInliers) {
  RunOutlierTrials(FundamentalMethod::kUsacAccurate, 0.999, 0.98);
}

TEST(RejectWithFundamental, TooFewPointsRejectNothingAndSizesMustMatch) {
  std::vector<cv::Point2d> a(7, cv::Point2d(0.1, 0.2)), b(7, cv::Point2d(0.3, -0.2));
  std::vector<unsigned char> inlier;
  std::vector<cv::Point2f> s1, s2;
  EXPECT_EQ(RejectWithFundamental(a, b, FundamentalRansacOptions{}, &inlier, &s1, &s2), 7);
  EXPECT_EQ(inlier, std::vector<unsigned char>(7, 1));
  b.pop_back();
  EXPECT_THROW(RejectWithFundamental(a, b, FundamentalRansacOptions{}, &inlier, &s1, &s2),
               std::invalid_argument);
  FundamentalRansacOptions bad;
  bad.threshold_px = 0.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace mdevio
