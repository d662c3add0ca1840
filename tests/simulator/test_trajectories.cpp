// Trajectories: exact derivatives against finite differences, B-spline properties, the EuRoC
// fit against the recorded ground truth, and the ground-robot motion it claims to be.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mdevio/simulator/euroc_trajectory.h"
#include "mdevio/simulator/parametric_trajectory.h"
#include "mdevio/simulator/suite.h"
#include "mdevio/simulator/uniform_bspline.h"

namespace mdevio::sim {
namespace {

using Eigen::Vector3d;

Vector3d LogMap(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Central differences with step h: errors O(h^2 * third derivative). Tolerances below are
// relative to the signal scale (1 + |value|) so that fast and slow trajectories are held alike.
void CheckDerivatives(const Trajectory& traj, int samples, double tol, const std::string& what) {
  std::mt19937_64 rng(99);
  const double h = 1e-4;
  std::uniform_real_distribution<double> u(2 * h, traj.duration_s() - 2 * h);
  double worst_v = 0, worst_a = 0, worst_w = 0;
  for (int i = 0; i < samples; ++i) {
    const double t = u(rng);
    const TrajectoryState s = traj.Evaluate(t), sp = traj.Evaluate(t + h), sm = traj.Evaluate(t - h);
    const Vector3d v_fd = (sp.p_w_b - sm.p_w_b) / (2 * h);
    const Vector3d a_fd = (sp.v_w - sm.v_w) / (2 * h);
    // Log(R(t-h)^T R(t+h)) / 2h is the body rate at t up to O(h^2).
    const Vector3d w_fd =
        LogMap(sm.q_w_b.toRotationMatrix().transpose() * sp.q_w_b.toRotationMatrix()) / (2 * h);
    worst_v = std::max(worst_v, (v_fd - s.v_w).norm() / (1 + s.v_w.norm()));
    worst_a = std::max(worst_a, (a_fd - s.a_w).norm() / (1 + s.a_w.norm()));
    worst_w = std::max(worst_w, (w_fd - s.w_b).norm() / (1 + s.w_b.norm()));
    ASSERT_NEAR(s.q_w_b.norm(), 1.0, 1e-12);
  }
  EXPECT_LT(worst_v, tol) << what << ": velocity vs d/dt position";
  EXPECT_LT(worst_a, tol) << what << ": acceleration vs d/dt velocity";
  EXPECT_LT(worst_w, tol) << what << ": angular velocity vs rotation differences";
}

TEST(UniformBSpline, DerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> c(20);
  for (double& x : c) x = u(rng);
  const UniformBSpline s(0.5, 0.3, 5, c);
  const double h = 1e-5;
  for (double t = s.t_start() + 0.01; t < s.t_end() - 0.01; t += 0.037) {
    double d1 = 0, d2 = 0, d1p = 0, d1m = 0;
    s.Evaluate(t, &d1, &d2);
    const double fp = s.Evaluate(t + h, &d1p), fm = s.Evaluate(t - h, &d1m);
    EXPECT_NEAR(d1, (fp - fm) / (2 * h), 1e-6 * (1 + std::abs(d1)));
    EXPECT_NEAR(d2, (d1p - d1m) / (2 * h), 1e-5 * (1 + std::abs(d2)));
  }
}

TEST(UniformBSpline, BlendingWeightsArePartitionOfUnity) {
  for (int degree = 1; degree <= 7; ++degree)
    for (double u = 0; u < 1; u += 0.1) {
      double w[8];
      UniformBSpline::Blend(degree, u, w);
      double sum = 0;
      for (int j = 0; j <= degree; ++j) {
        EXPECT_GE(w[j], -1e-15);
        sum += w[j];
      }
      EXPECT_NEAR(sum, 1.0, 1e-14);
    }
}

TEST(UniformBSpline, FitReproducesPolynomialsUpToItsDegree) {
  std::vector<double> t, linear, cubic;
  for (int i = 0; i <= 400; ++i) {
    const double x = 0.01 * i;
    t.push_back(x);
    linear.push_back(2.0 - 0.7 * x);
    cubic.push_back(0.3 * x * x * x - x * x + 0.5);
  }
  // The second-difference penalty vanishes on straight lines, so a line is exact with it on.
  const UniformBSpline l = UniformBSpline::Fit(t, linear, 0.1, 5, 1e-2);
  const UniformBSpline c = UniformBSpline::Fit(t, cubic, 0.1, 5, 0.0);
  for (double x = 0; x <= 4.0; x += 0.013) {
    EXPECT_NEAR(l.Evaluate(x), 2.0 - 0.7 * x, 1e-9);
    double d1 = 0, d2 = 0;
    EXPECT_NEAR(c.Evaluate(x, &d1, &d2), 0.3 * x * x * x - x * x + 0.5, 1e-8);
    EXPECT_NEAR(d1, 0.9 * x * x - 2 * x, 1e-6);
    EXPECT_NEAR(d2, 1.8 * x - 2, 1e-4);
  }
}

TEST(ParametricTrajectory, EnvelopeAndYawFromVelocityHaveExactDerivatives) {
  ParametricTrajectoryConfig c;
  c.duration_s = 6;
  std::vector<double> cx, cy;
  for (int i = 0; i < 20; ++i) {
    cx.push_back(std::cos(0.4 * i) * 3);
    cy.push_back(std::sin(0.4 * i) * 2);
  }
  c.x.spline = std::make_shared<const UniformBSpline>(0.0, 0.5, 5, cx);
  c.y.spline = std::make_shared<const UniformBSpline>(0.0, 0.5, 5, cy);
  c.yaw_from_velocity = true;
  c.z.sinusoids = {{0.3, 1.3, 0.2}};
  c.pitch.sinusoids = {{0.4, 0.7, 0.1}};
  c.roll.sinusoids = {{0.5, 0.9, 0.3}};
  for (Channel* ch : {&c.z, &c.pitch, &c.roll}) ch->envelope = {0.1, 1.0, 4.0};
  CheckDerivatives(ParametricTrajectory(c), 200, 1e-5, "synthetic");
}

TEST(SuiteTrajectories, DerivativesMatchFiniteDifferences) {
  for (const SuiteEntry& e : SuiteEntries()) {
    if (e.name == "euroc_mav") continue;  // needs ../shared; tested below
    SuiteOptions o;
    o.duration_s = e.name == "long_ground_10hz" ? 40.0 : 0.0;
    const Scenario s = MakeSuiteScenario(e.name, o);
    CheckDerivatives(*s.trajectory, 200, 2e-5, e.name);
  }
}

TEST(SuiteTrajectories, GroundRobotLooksLikeAQuadruped) {
  const Scenario s = MakeSuiteScenario("ground_street");
  std::vector<double> speed, cam_z;
  double yaw_change = 0;
  Vector3d prev_dir = Vector3d::Zero();
  for (double t = 0; t <= s.trajectory->duration_s(); t += 0.01) {
    const TrajectoryState st = s.trajectory->Evaluate(t);
    speed.push_back(st.v_w.head<2>().norm());
    cam_z.push_back((st.q_w_b * s.T_b_c.translation() + st.p_w_b).z());
    const Vector3d dir = st.q_w_b * s.T_b_c.linear().col(2);  // optical axis
    if (prev_dir.norm() > 0) yaw_change += std::atan2(prev_dir.x() * dir.y() - prev_dir.y() * dir.x(),
                                                      prev_dir.head<2>().dot(dir.head<2>()));
    prev_dir = dir;
  }
  std::sort(speed.begin(), speed.end());
  EXPECT_NEAR(speed[speed.size() / 2], 1.0, 0.03) << "median speed [m/s]";
  const auto [zmin, zmax] = std::minmax_element(cam_z.begin(), cam_z.end());
  EXPECT_GT(*zmin, 0.43);
  EXPECT_LT(*zmax, 0.57);
  EXPECT_GT(*zmax - *zmin, 0.03) << "gait bobbing of a few cm";
  EXPECT_NEAR(yaw_change, M_PI / 2, 0.15) << "one left turn at the corner";
}

TEST(EurocTrajectory, SplineFollowsTheRecordedGroundTruth) {
  const std::string path = std::string(MDEVIO_SHARED_DATA) + "/trajectories/euroc/V1_02_medium.txt";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "reference data not found: " << path;
  EurocTrajectoryOptions o;
  o.duration_s = 30;
  EurocFitReport r;
  const auto traj = FitEurocTrajectory(path, o, &r);
  EXPECT_GT(r.samples, 5900);
  // Vicon ground truth is ~mm accurate; a 0.1 s quintic spline follows it to a few mm and
  // ~0.5 degree (the rest is the high-frequency jitter the spline is meant to remove).
  EXPECT_LT(r.rms_position_m, 0.003);
  EXPECT_LT(r.max_position_m, 0.02);
  EXPECT_LT(r.rms_rotation_deg, 0.5);
  EXPECT_LT(r.max_abs_pitch_deg, 60.0) << "fitted Euler angles must stay away from gimbal lock";
  CheckDerivatives(*traj, 200, 2e-5, "euroc V1_02_medium");
}

TEST(EurocTrajectory, MalformedFileNamesFileAndLine) {
  const std::string path = testing::TempDir() + "/bad_traj.txt";
  {
    std::ofstream out(path);
    out << "# timestamp(s) tx ty tz qx qy qz qw\n";
    for (int i = 0; i < 12; ++i) out << 1.0 + 0.005 * i << " 0 0 0 0 0 0 1\n";
    out << "1.2 0 0 abc 0 0 0 1\n";
  }
  try {
    FitEurocTrajectory(path, {});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":14"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FitEurocTrajectory(testing::TempDir() + "/does_not_exist.txt", {}), std::runtime_error);
}

}  // namespace
}  // namespace mdevio::sim
