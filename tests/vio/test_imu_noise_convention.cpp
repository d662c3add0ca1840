// VINS-Mono's noise keys (per-sample standard deviations) and Kalibr's (continuous densities)
// give the same preintegration covariance once converted (vio_config.h, docs/configuration.md).
// The reference is VINS-Mono's discrete covariance propagation, written out below from its
// model: each midpoint step takes two independent accelerometer and gyroscope noise samples
// (start and end of the step) of variance sigma^2, weighted by half, and bias increments of
// variance sigma_w^2, all without a dt scaling of the variances.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "datasets/temp_dir.h"
#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/factors/so3.h"
#include "vio_config.h"

namespace mdevio::vio {
namespace {

using Mat15 = Eigen::Matrix<double, 15, 15>;
using Mat3 = Eigen::Matrix3d;

// A 200 Hz stream with rotation about all axes (up to ~1.5 rad/s) and varying specific force.
std::vector<ImuSample> Stream(int n, double dt) {
  std::vector<ImuSample> s(n + 1);
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    s[k].t_ns = static_cast<int64_t>(std::llround(t * 1e9));
    s[k].gyr = Eigen::Vector3d(0.8 * std::sin(2.1 * t), -0.5 + 0.6 * std::cos(1.3 * t),
                               1.2 * std::sin(0.7 * t + 0.4));
    s[k].acc = Eigen::Vector3d(1.5 * std::cos(1.7 * t), 0.9 * std::sin(2.9 * t),
                               9.81 + 2.0 * std::sin(1.1 * t));
  }
  return s;
}

struct VinsNoise {
  double acc_n, gyr_n, acc_w, gyr_w;  // per sample, as in VINS-Mono's yaml
};

// VINS-Mono's covariance of [dp dθ dv dba dbg] (the same order and right-perturbed rotation as
// ImuPreintegration) over the stream, linearized at biases (ba, bg).
Mat15 VinsMonoCovariance(const std::vector<ImuSample>& s, const VinsNoise& q,
                         const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  Mat15 P = Mat15::Zero();
  Eigen::Quaterniond dq = Eigen::Quaterniond::Identity();
  // Noise inputs [na0 ng0 na1 ng1 nwa nwg] and their variances.
  Eigen::Matrix<double, 18, 1> var;
  var << Eigen::Vector3d::Constant(q.acc_n * q.acc_n), Eigen::Vector3d::Constant(q.gyr_n * q.gyr_n),
      Eigen::Vector3d::Constant(q.acc_n * q.acc_n), Eigen::Vector3d::Constant(q.gyr_n * q.gyr_n),
      Eigen::Vector3d::Constant(q.acc_w * q.acc_w), Eigen::Vector3d::Constant(q.gyr_w * q.gyr_w);
  const Mat3 I = Mat3::Identity();
  for (size_t k = 1; k < s.size(); ++k) {
    const double h = (s[k].t_ns - s[k - 1].t_ns) * 1e-9;
    const Eigen::Vector3d w = 0.5 * (s[k - 1].gyr + s[k].gyr) - bg;
    // VINS-Mono's first-order quaternion step (normalized here; it differs by O((w h)^2)).
    const Eigen::Quaterniond dq1 =
        (dq * Eigen::Quaterniond(1, 0.5 * h * w.x(), 0.5 * h * w.y(), 0.5 * h * w.z()))
            .normalized();
    const Mat3 R0 = dq.toRotationMatrix(), R1 = dq1.toRotationMatrix();
    const Mat3 A0 = Skew(Eigen::Vector3d(s[k - 1].acc - ba));
    const Mat3 A1 = Skew(Eigen::Vector3d(s[k].acc - ba));
    const Mat3 Wx = Skew(w);
    const Mat3 D = R0 * A0 + R1 * A1 * (I - Wx * h);  // d(2 x midpoint acc)/dθ, up to sign
    Mat15 F = Mat15::Identity();
    F.block<3, 3>(0, 3) = -0.25 * h * h * D;
    F.block<3, 3>(0, 6) = h * I;
    F.block<3, 3>(0, 9) = -0.25 * h * h * (R0 + R1);
    F.block<3, 3>(0, 12) = 0.25 * h * h * h * R1 * A1;
    F.block<3, 3>(3, 3) = I - Wx * h;
    F.block<3, 3>(3, 12) = -h * I;
    F.block<3, 3>(6, 3) = -0.5 * h * D;
    F.block<3, 3>(6, 9) = -0.5 * h * (R0 + R1);
    F.block<3, 3>(6, 12) = 0.5 * h * h * R1 * A1;
    Eigen::Matrix<double, 15, 18> G = Eigen::Matrix<double, 15, 18>::Zero();
    for (int j : {3, 9}) {  // the two gyroscope samples
      G.block<3, 3>(0, j) = -0.125 * h * h * h * R1 * A1;
      G.block<3, 3>(3, j) = 0.5 * h * I;
      G.block<3, 3>(6, j) = -0.25 * h * h * R1 * A1;
    }
    G.block<3, 3>(0, 0) = 0.25 * h * h * R0;
    G.block<3, 3>(0, 6) = 0.25 * h * h * R1;
    G.block<3, 3>(6, 0) = 0.5 * h * R0;
    G.block<3, 3>(6, 6) = 0.5 * h * R1;
    G.block<3, 3>(9, 12) = h * I;
    G.block<3, 3>(12, 15) = h * I;
    P = F * P * F.transpose() + G * var.asDiagonal() * G.transpose();
    dq = dq1;
  }
  return P;
}

Mat15 ProjectCovariance(const std::vector<ImuSample>& s, const ImuNoiseParams& p,
                        const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  ImuPreintegration pre(p, s[0].acc, s[0].gyr, ba, bg);
  for (size_t k = 1; k < s.size(); ++k)
    pre.Integrate((s[k].t_ns - s[k - 1].t_ns) * 1e-9, s[k].acc, s[k].gyr);
  return pre.covariance();
}

// The generalized eigenvalues of (A, B): all 1 when A = B; their range says how far apart the
// two covariances are in every direction (whitened by B).
Eigen::VectorXd Ratios(const Mat15& A, const Mat15& B) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat15> es(0.5 * (A + A.transpose()),
                                                     0.5 * (B + B.transpose()));
  return es.eigenvalues();
}

// Loads a file through LoadVioConfig and resolves its noise at period dt (the program's path).
ImuNoiseParams FromFile(const std::string& text, double dt) {
  test::TempDir dir;
  const std::string path = dir.str() + "/noise.yaml";
  std::ofstream(path) << text;
  const VioConfig c = LoadVioConfig(path);
  ImuNoiseParams p;
  datasets::ImuCalibration seq;  // states nothing: every value from the file
  ResolveImuNoise(c.noise, seq, dt, path, "synthetic", &p);
  return p;
}

TEST(ImuNoiseConvention, VinsMonoKeysGiveVinsMonosCovarianceAfterConversion) {
  const double dt = 0.005;  // 200 Hz
  const Eigen::Vector3d ba(0.05, -0.02, 0.1), bg(0.01, 0.0, -0.005);
  const VinsNoise vins{0.08, 0.004, 0.00004, 2.0e-6};  // VINS-Mono's EuRoC yaml
  for (int n : {20, 100, 400}) {  // 0.1 s, 0.5 s, 2 s between keyframes
    const std::vector<ImuSample> s = Stream(n, dt);
    const Mat15 P_vins = VinsMonoCovariance(s, vins, ba, bg);
    // The same numbers under VINS-Mono's keys, through the configuration.
    const ImuNoiseParams p = FromFile(
        "acc_n: 0.08\ngyr_n: 0.004\nacc_w: 0.00004\ngyr_w: 2.0e-6\n", dt);
    const Eigen::VectorXd r = Ratios(ProjectCovariance(s, p, ba, bg), P_vins);
    // Measured ranges [0.99993, 1.0025], [0.99903, 1.0001], [0.99023, 1.0003]. What remains is
    // VINS-Mono's first-order rotation transition I - [w]x dt against the exact Exp(w dt)^T
    // here (with the exact one in the reference all three stay within 0.5 %), so it grows with
    // the angle turned; the conventions themselves agree.
    const double tol = n <= 100 ? 0.005 : 0.015;
    std::printf("%d steps: generalized eigenvalues in [%.5f, %.5f]\n", n, r.minCoeff(), r.maxCoeff());
    EXPECT_GT(r.minCoeff(), 1.0 - tol) << n << " steps: " << r.transpose();
    EXPECT_LT(r.maxCoeff(), 1.0 + tol) << n << " steps: " << r.transpose();
    // The bias blocks are exactly equal.
    const Mat15 P = ProjectCovariance(s, p, ba, bg);
    EXPECT_NEAR(P(9, 9) / P_vins(9, 9), 1.0, 1e-12);
    EXPECT_NEAR(P(14, 14) / P_vins(14, 14), 1.0, 1e-12);

    // Read as densities (what mdevio_vio did before), the same numbers are 2/dt = 400x (white
    // noise) and 1/dt = 200x (random walk) too large: the comparison tells them apart.
    ImuNoiseParams wrong;
    wrong.acc_n = vins.acc_n;
    wrong.gyr_n = vins.gyr_n;
    wrong.acc_w = vins.acc_w;
    wrong.gyr_w = vins.gyr_w;
    const Mat15 P_wrong = ProjectCovariance(s, wrong, ba, bg);
    EXPECT_NEAR(P_wrong(6, 6) / P_vins(6, 6), 400.0, 400.0 * 0.02) << n;  // velocity ~ white
    EXPECT_NEAR(P_wrong(9, 9) / P_vins(9, 9), 200.0, 1e-9) << n;
  }
}

TEST(ImuNoiseConvention, KalibrKeysWithTheConvertedDensitiesGiveTheSameCovariance) {
  const double dt = 0.005;
  const Eigen::Vector3d ba(0.05, -0.02, 0.1), bg(0.01, 0.0, -0.005);
  const std::vector<ImuSample> s = Stream(100, dt);
  const ImuNoiseParams from_vins =
      FromFile("acc_n: 0.08\ngyr_n: 0.004\nacc_w: 0.00004\ngyr_w: 2.0e-6\n", dt);
  // The documented conversion, written as densities under Kalibr's keys.
  char text[512];
  std::snprintf(text, sizeof(text),
                "accelerometer_noise_density: %.17g\ngyroscope_noise_density: %.17g\n"
                "accelerometer_random_walk: %.17g\ngyroscope_random_walk: %.17g\n",
                0.08 * std::sqrt(dt / 2), 0.004 * std::sqrt(dt / 2), 0.00004 * std::sqrt(dt),
                2.0e-6 * std::sqrt(dt));
  const ImuNoiseParams from_kalibr = FromFile(text, 0.0);  // densities need no rate
  const Mat15 A = ProjectCovariance(s, from_vins, ba, bg);
  const Mat15 B = ProjectCovariance(s, from_kalibr, ba, bg);
  EXPECT_LT((A - B).norm(), 1e-12 * B.norm());
  const Eigen::VectorXd r = Ratios(B, VinsMonoCovariance(s, {0.08, 0.004, 0.00004, 2.0e-6}, ba, bg));
  EXPECT_GT(r.minCoeff(), 0.995) << r.transpose();
  EXPECT_LT(r.maxCoeff(), 1.005) << r.transpose();
}

}  // namespace
}  // namespace mdevio::vio
