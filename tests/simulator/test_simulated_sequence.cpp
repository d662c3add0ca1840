// The in-process sequence and its EuRoC output: determinism for a seed, consistency of frames
// with the ground truth, plausible images for every preset, and the round trip through
// EurocWriter -> ReadEuroc giving back the same values.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "mdevio/datasets/depth_map_io.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/simulator/sequence_output.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::sim {
namespace {

Scenario Short(const std::string& name, double seconds, uint64_t seed = 1) {
  SuiteOptions o;
  o.duration_s = seconds;
  o.seed = seed;
  o.shared_data_dir = MDEVIO_SHARED_DATA;
  return MakeSuiteScenario(name, o);
}

TEST(SimulatedSequence, SameSeedSameSequenceOtherSeedOtherNoise) {
  SimulatedSequence a(Short("rich_handheld", 1.0)), b(Short("rich_handheld", 1.0)), c(Short("rich_handheld", 1.0, 2));
  ASSERT_EQ(a.num_frames(), 21u);
  SimFrame fa, fb;
  ASSERT_TRUE(a.Next(&fa));
  ASSERT_TRUE(b.Next(&fb));
  EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.depth_m, fb.depth_m, cv::NORM_INF), 0.0);
  if (a.has_networks()) {
    EXPECT_EQ(cv::norm(fa.stable_inv_depth, fb.stable_inv_depth, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(fa.flicker_inv_depth, fb.flicker_inv_depth, cv::NORM_INF), 0.0);
  }
  ASSERT_EQ(a.imu_samples().size(), b.imu_samples().size());
  for (size_t k = 0; k < a.imu_samples().size(); ++k) {
    ASSERT_EQ(a.imu_samples()[k].acc, b.imu_samples()[k].acc);
    ASSERT_EQ(a.imu_samples()[k].gyr, b.imu_samples()[k].gyr);
  }
  // Random access gives the frame that sequential access gave.
  EXPECT_EQ(cv::norm(a.RenderFrame(0).image, fa.image, cv::NORM_INF), 0.0);
  // Another seed: another world texture, noise and IMU noise.
  const SimFrame fc = c.RenderFrame(0);
  EXPECT_GT(cv::norm(fa.image, fc.image, cv::NORM_L1) / fa.image.total(), 1.0);
  EXPECT_NE(a.imu_samples()[3].acc, c.imu_samples()[3].acc);
}

TEST(SimulatedSequence, FramesSitOnImuSamplesWithTheCalibratedExtrinsic) {
  SimulatedSequence seq(Short("ground_street", 2.0));
  const auto gt = seq.ground_truth();
  const auto imu = seq.imu_records();
  ASSERT_EQ(gt.size(), imu.size());
  ASSERT_EQ(imu.size(), 401u);
  EXPECT_EQ(seq.num_frames(), 41u);
  const SimFrame f = seq.RenderFrame(7);
  EXPECT_EQ(f.t_ns, gt[70].t_ns);
  EXPECT_EQ(f.t_ns - seq.RenderFrame(6).t_ns, 50'000'000);
  EXPECT_LT((f.T_w_b.translation() - gt[70].p_w_b).norm(), 1e-12);
  EXPECT_LT((f.T_w_c.matrix() - (f.T_w_b * seq.camera_calibration().T_b_c).matrix()).norm(), 1e-12);
  // The extrinsic is EuRoC's, not the identity; the camera looks forward along the street.
  EXPECT_GT(seq.camera_calibration().T_b_c.translation().norm(), 0.05);
  const Eigen::Vector3d optical_axis_w = f.T_w_c.linear().col(2);
  EXPECT_LT(std::abs(optical_axis_w.z()), 0.1);
}

TEST(SimulatedSequence, EveryPresetRendersAPlausibleImage) {
  for (const SuiteEntry& e : SuiteEntries()) {
    if (e.name == "euroc_mav" &&
        !std::filesystem::exists(std::string(MDEVIO_SHARED_DATA) + "/trajectories/euroc/V1_02_medium.txt")) {
      continue;  // needs the reference data
    }
    SimulatedSequence seq(Short(e.name, 2.0));
    const SimFrame f = seq.RenderFrame(seq.num_frames() / 2);
    cv::Scalar mean, stddev;
    cv::meanStdDev(f.image, mean, stddev);
    EXPECT_GT(mean[0], 20) << e.name;
    EXPECT_LT(mean[0], 235) << e.name;
    EXPECT_GT(stddev[0], 3) << e.name;
    EXPECT_GT(cv::countNonZero(f.depth_m > 0), 0.7 * f.depth_m.total()) << e.name << ": mostly geometry in view";
    // Shi-Tomasi corners: KLT needs some everywhere, many in the rich scenes.
    std::vector<cv::Point2f> corners;
    cv::goodFeaturesToTrack(f.image, corners, 300, 0.01, 10);
    EXPECT_GT(corners.size(), 20u) << e.name;
    if (e.name == "rich_handheld") {
      EXPECT_GT(corners.size(), 200u);
    }
  }
}

TEST(SimulatedSequence, RejectsInconsistentConfiguration) {
  Scenario s = Short("rich_handheld", 1.0);
  s.camera_rate_hz = 30;  // does not divide 200 Hz
  EXPECT_THROW(SimulatedSequence{s}, std::invalid_argument);
  Scenario t = Short("rich_handheld", 1.0);
  t.world.reset();
  EXPECT_THROW(SimulatedSequence{t}, std::invalid_argument);
  EXPECT_THROW(MakeSuiteScenario("no_such_sequence"), std::invalid_argument);
  SuiteOptions o;
  o.shared_data_dir = "/nonexistent";
  EXPECT_THROW(MakeSuiteScenario("euroc_mav", o), std::runtime_error);
}

TEST(SimulatedSequence, EurocRoundTripGivesTheSameValues) {
  const std::string root = testing::TempDir() + "/mdevio_sim_roundtrip";
  std::filesystem::remove_all(root);
  SimulatedSequence seq(Short("lowtex_corridor", 0.5));
  const OutputStats st = WriteSimulatedEuroc(seq, root);
  ASSERT_EQ(st.frames, 11u);
  const datasets::Sequence r = datasets::ReadEuroc(root, {});
  const datasets::CameraCalibration c = seq.camera_calibration();
  EXPECT_EQ(r.camera.width, c.width);
  EXPECT_EQ(r.camera.height, c.height);
  EXPECT_EQ(r.camera.fx, c.fx);
  EXPECT_EQ(r.camera.fy, c.fy);
  EXPECT_EQ(r.camera.cx, c.cx);
  EXPECT_EQ(r.camera.cy, c.cy);
  // Written as radial-tangential with zero coefficients, which every EuRoC reader knows.
  for (double k : r.camera.distortion) EXPECT_EQ(k, 0.0);
  EXPECT_LT((r.camera.T_b_c.matrix() - c.T_b_c.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(r.imu.acc_n, seq.scenario().imu.acc_n);
  EXPECT_EQ(r.imu.gyr_w, seq.scenario().imu.gyr_w);
  const auto imu = seq.imu_records();
  ASSERT_EQ(r.imu_records.size(), imu.size());
  for (size_t k = 0; k < imu.size(); ++k) {
    ASSERT_EQ(r.imu_records[k].t_ns, imu[k].t_ns);
    ASSERT_EQ(r.imu_records[k].acc, imu[k].acc) << "row " << k;
    ASSERT_EQ(r.imu_records[k].gyr, imu[k].gyr) << "row " << k;
  }
  const auto gt = seq.ground_truth();
  ASSERT_EQ(r.ground_truth.size(), gt.size());
  for (size_t k = 0; k < gt.size(); ++k) {
    ASSERT_EQ(r.ground_truth[k].t_ns, gt[k].t_ns);
    ASSERT_EQ(r.ground_truth[k].p_w_b, gt[k].p_w_b);
    ASSERT_EQ(r.ground_truth[k].v_w, gt[k].v_w);
    ASSERT_EQ(r.ground_truth[k].ba, gt[k].ba);
    ASSERT_EQ(r.ground_truth[k].bg, gt[k].bg);
    ASSERT_LT(r.ground_truth[k].q_w_b.angularDistance(gt[k].q_w_b), 1e-15);
  }
  ASSERT_EQ(r.frames.size(), seq.num_frames());
  datasets::Sequence with_depth = r;
  datasets::DepthSourceConfig dc;
  dc.folder = root + "/mav0/depth0/data";  // EurocWriter: mav0/<folder>/data/<t_ns>.npy
  datasets::AttachDepthMaps(with_depth, dc);
  for (size_t k = 0; k < r.frames.size(); k += 5) {
    const SimFrame f = seq.RenderFrame(k);
    EXPECT_EQ(r.frames[k].t_ns, f.t_ns);
    EXPECT_EQ(cv::norm(datasets::LoadFrameImage(r, k), f.image, cv::NORM_INF), 0.0) << "frame " << k;
    EXPECT_EQ(cv::norm(datasets::LoadFrameDepth(with_depth, k, dc), f.depth_m, cv::NORM_INF), 0.0) << "frame " << k;
  }
  if (seq.has_networks()) {
    EXPECT_TRUE(std::filesystem::exists(root + "/mav0/depth_networks.yaml"));
    datasets::DepthSourceConfig nc;
    nc.folder = root + "/mav0/depth_stable/data";
    nc.kind = datasets::DepthKind::kRelativeInverseDepth;
    datasets::Sequence with_net = r;
    datasets::AttachDepthMaps(with_net, nc);
    EXPECT_EQ(datasets::LoadFrameDepth(with_net, 0, nc).type(), CV_32F);
  }
  // Writing again into the same folder is refused unless asked for.
  SimulatedSequence again(Short("lowtex_corridor", 0.5));
  EXPECT_ANY_THROW(WriteSimulatedEuroc(again, root));
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace mdevio::sim
