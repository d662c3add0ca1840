// Initialization on a simulator sequence (rich_handheld): the simulator's own
// trajectory, IMU (white noise, bias random walk, non-zero ba and bg) and EuRoC
// extrinsic; features are true projections of surface points taken from the
// rendered ground-truth depth, visible where the depth of the later frame
// agrees (occlusion-aware), with 0.5 px noise. No tracker is involved.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mdevio/backend/initializer.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::backend {
namespace {

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

TEST(VisualInertialInitializerSimulator, RichHandheldWindows) {
  sim::SuiteOptions suite;
  suite.duration_s = 4.0;
  sim::Scenario scenario = sim::MakeSuiteScenario("rich_handheld", suite);
  scenario.render.supersample = 1;  // only depth is used
  sim::SimulatedSequence seq(scenario);
  const sim::PinholeCamera& cam = scenario.camera;

  std::vector<ImuSample> imu;
  for (const sim::SimulatedImuSample& s : seq.imu_samples()) {
    ImuSample m;
    m.t_ns = seq.ToNs(s.t_s);
    m.acc = s.acc;
    m.gyr = s.gyr;
    imu.push_back(m);
  }
  const datasets::ImuCalibration imu_calib = seq.imu_calibration();
  ImuNoiseParams noise;
  noise.acc_n = imu_calib.acc_n;
  noise.gyr_n = imu_calib.gyr_n;
  noise.acc_w = imu_calib.acc_w;
  noise.gyr_w = imu_calib.gyr_w;

  const int kNumFrames = 10, kStride = 2;  // 20 Hz sequence -> 10 Hz window
  const VisualInertialInitializer init{InitializerOptions{}};
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0.0, 0.5);  // px
  int windows = 0;
  // Two windows: starting at 1.0 s and at 2.0 s.
  for (const size_t first : {size_t{20}, size_t{40}}) {
    SCOPED_TRACE("window starting at frame " + std::to_string(first));
    ASSERT_LE(first + kStride * (kNumFrames - 1), seq.num_frames() - 1);
    std::vector<sim::SimFrame> sim_frames;
    for (int k = 0; k < kNumFrames; ++k) sim_frames.push_back(seq.RenderFrame(first + kStride * k));

    // Surface points seen by the first frame, on a pixel grid.
    std::vector<Eigen::Vector3d> landmarks;
    const cv::Mat& d0 = sim_frames[0].depth_m;
    for (int v = 20; v < cam.height - 20; v += 30) {
      for (int u = 20; u < cam.width - 20; u += 30) {
        const float z = d0.at<float>(v, u);
        if (!(z > 0.3f)) continue;
        const Eigen::Vector3d p_c((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
        landmarks.push_back(sim_frames[0].T_w_c * p_c);
      }
    }
    ASSERT_GT(landmarks.size(), 100u);

    std::vector<InitFrame> frames(kNumFrames);
    for (int k = 0; k < kNumFrames; ++k) {
      frames[k].t_ns = sim_frames[k].t_ns;
      const Eigen::Isometry3d T_c_w = sim_frames[k].T_w_c.inverse();
      for (size_t id = 0; id < landmarks.size(); ++id) {
        const Eigen::Vector3d p_c = T_c_w * landmarks[id];
        if (!(p_c.z() > 0.1)) continue;
        const double u = cam.fx * p_c.x() / p_c.z() + cam.cx;
        const double v = cam.fy * p_c.y() / p_c.z() + cam.cy;
        if (u < 1 || v < 1 || u > cam.width - 2 || v > cam.height - 2) continue;
        const float d = sim_frames[k].depth_m.at<float>(static_cast<int>(std::lround(v)),
                                                        static_cast<int>(std::lround(u)));
        if (!(std::abs(d - p_c.z()) < 0.02 * p_c.z())) continue;  // occluded
        const double un = u + gauss(rng), vn = v + gauss(rng);
        frames[k].features[static_cast<int64_t>(id)] =
            Eigen::Vector3d((un - cam.cx) / cam.fx, (vn - cam.cy) / cam.fy, 1.0);
      }
      if (k > 0) {
        frames[k].imu_from_prev = std::make_shared<ImuPreintegration>(IntegrateImuInterval(
            imu, frames[k - 1].t_ns, frames[k].t_ns, noise, Eigen::Vector3d::Zero(),
            Eigen::Vector3d::Zero()));
      }
    }

    const InitResult r = init.Initialize(frames, scenario.T_b_c);
    ASSERT_TRUE(r.success) << r.failure_reason;
    const int l = r.reference_frame;
    const double scale_true =
        (sim_frames[kNumFrames - 1].T_w_c.translation() - sim_frames[l].T_w_c.translation()).norm();
    const Eigen::Vector3d g_cl_true =
        sim_frames[l].T_w_c.linear().transpose() * Eigen::Vector3d(0, 0, -9.81);
    const double scale_err = std::abs(r.scale / scale_true - 1.0);
    const double g_err = AngleDeg(r.gravity_in_c0, g_cl_true);
    // Measured (windows @20 / @40): scale 2.02% / 0.81%, gravity 0.52 / 0.46 deg, tilt 0.52 /
    // 0.49 deg. Pixel-noise seeds 1-10: worst 2.0%, 0.54 deg; IMU-noise seeds 100-119 (the
    // scenario's imu.seed): worst 2.9% (1.7x), 0.54 deg (1.8x), tilt 0.58 deg (1.7x). Other
    // suite seeds redraw the trajectory and are another test: seeds 2 and 4 leave the
    // first frame's landmarks (0 in common), 3 and 5 reach 6.3% scale and 1.4 deg.
    EXPECT_LT(scale_err, 0.05);
    EXPECT_LT(g_err, 1.0);
    double max_tilt = 0.0;
    for (int k = 0; k < kNumFrames; ++k) {
      const Eigen::Quaterniond q_true(sim_frames[k].T_w_b.linear());
      max_tilt = std::max(max_tilt, AngleDeg(r.states[k].q_w_b.conjugate() * Eigen::Vector3d(0, 0, -1),
                                             q_true.conjugate() * Eigen::Vector3d(0, 0, -1)));
    }
    EXPECT_LT(max_tilt, 1.0);
    std::printf("rich_handheld window @%zu: l=%d, %zu landmarks, scale err %.2f%% (linear %.2f%%), "
                "gravity err %.3f deg, max tilt %.3f deg, baseline %.3f m\n",
                first, l, landmarks.size(), 100 * scale_err,
                100 * std::abs(r.scale_linear / scale_true - 1.0), g_err, max_tilt, scale_true);
    ++windows;
  }
  EXPECT_EQ(windows, 2);
}

}  // namespace
}  // namespace mdevio::backend
