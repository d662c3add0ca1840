// The VIO programs' YAML configuration: VINS-Mono keys map onto the option structs, and every
// bad file or value is an error naming the file and the key.
#include "vio_config.h"

#include <fstream>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/temp_dir.h"

namespace mdevio::vio {
namespace {

std::string Write(const test::TempDir& dir, const std::string& text) {
  const std::string path = dir.str() + "/config.yaml";
  std::ofstream(path) << text;
  return path;
}

// Loading `text` throws a runtime_error whose message holds the file name and `needle`.
void ExpectError(const std::string& text, const std::string& needle) {
  test::TempDir dir;
  const std::string path = Write(dir, text);
  try {
    LoadVioConfig(path);
    FAIL() << "no error for:\n" << text;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(VioConfig, ReadsVinsMonoKeysIncludingAnOpenCvHeaderAndMatrices) {
  test::TempDir dir;
  const std::string path = Write(dir, R"(%YAML:1.0
model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters: {k1: -0.28, k2: 0.07, p1: 0.0002, p2: 0.00002}
projection_parameters: {fx: 458.6, fy: 457.3, cx: 367.2, cy: 248.4}
extrinsicRotation: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [0, -1, 0, 1, 0, 0, 0, 0, 1]
extrinsicTranslation: {rows: 3, cols: 1, dt: d, data: [0.05, -0.02, 0.01]}
acc_n: 0.08
gyr_n: 0.004
acc_w: 0.00004
gyr_w: 2.0e-6
g_norm: 9.805
estimate_extrinsic: 1
estimate_td: 1
td: 0.004
max_cnt: 120
min_dist: 25
keyframe_parallax: 12.0
max_solver_time: 0.03
max_num_iterations: 6
realtime: 1
max_bridge_s: 3
min_tracked_features: 5
min_features_for_outlier_check: 15
reinit_from_bridge: 0
bridge_velocity_sigma: 0.2
bridge_velocity_sigma_growth: 0.3
)");
  const VioConfig c = LoadVioConfig(path);
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_EQ(c.camera->width, 752);
  EXPECT_DOUBLE_EQ(c.camera->fx, 458.6);
  EXPECT_DOUBLE_EQ(c.camera->distortion[0], -0.28);
  ASSERT_TRUE(c.R_i_c && c.p_i_c);
  EXPECT_NEAR((*c.R_i_c)(0, 1), -1.0, 1e-12);
  EXPECT_NEAR((*c.R_i_c)(1, 0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.p_i_c->x(), 0.05);
  EXPECT_DOUBLE_EQ(*c.noise.acc_n, 0.08);
  EXPECT_DOUBLE_EQ(*c.noise.gyr_w, 2.0e-6);
  EXPECT_FALSE(c.noise.acc_density.has_value());
  EXPECT_DOUBLE_EQ(c.estimator.imu.gravity_w.z(), -9.805);
  EXPECT_DOUBLE_EQ(c.init.gravity_magnitude, 9.805);
  EXPECT_TRUE(c.estimator.estimate_extrinsic);
  EXPECT_TRUE(c.estimator.estimate_td);
  EXPECT_DOUBLE_EQ(c.estimator.td_s, 0.004);
  EXPECT_EQ(c.tracker.max_features, 120);
  EXPECT_DOUBLE_EQ(c.tracker.min_distance_px, 25.0);
  EXPECT_DOUBLE_EQ(c.estimator.features.keyframe_parallax_px, 12.0);
  EXPECT_DOUBLE_EQ(c.estimator.max_solver_time_s, 0.03);
  EXPECT_EQ(c.estimator.max_num_iterations, 6);
  EXPECT_DOUBLE_EQ(c.estimator.max_bridge_s, 3.0);
  EXPECT_TRUE(c.estimator.realtime);
  EXPECT_EQ(c.estimator.min_tracked_features, 5);
  EXPECT_EQ(c.estimator.min_features_for_outlier_check, 15);
  EXPECT_FALSE(c.estimator.reinit_from_bridge);
  EXPECT_DOUBLE_EQ(c.estimator.bridge_velocity_sigma_mps, 0.2);
  EXPECT_DOUBLE_EQ(c.estimator.bridge_velocity_sigma_growth, 0.3);
}

TEST(VioConfig, TheShippedConfigurationsLoad) {
  for (const char* f : {"/config/sim_default.yaml", "/config/euroc_mono.yaml"}) {
    const VioConfig c = LoadVioConfig(std::string(MDEVIO_SOURCE_DIR) + f);
    EXPECT_EQ(c.tracker.max_features, 150) << f;
    EXPECT_EQ(c.estimator.window_size, 10) << f;
    EXPECT_FALSE(c.estimator.realtime) << f;  // offline runs repeat bit for bit
    EXPECT_TRUE(c.ignored_keys.empty()) << f;
    EXPECT_FALSE(c.freq_hz.has_value()) << f;  // every frame to the estimator, as before
    EXPECT_FALSE(c.noise.any_vins()) << f;
  }
  // euroc_mono.yaml always meant its numbers as densities: now under the Kalibr keys.
  const VioConfig e = LoadVioConfig(std::string(MDEVIO_SOURCE_DIR) + "/config/euroc_mono.yaml");
  EXPECT_EQ(e.noise.acc_density, 0.08);
  EXPECT_EQ(e.noise.gyr_density, 0.004);
  EXPECT_EQ(e.noise.acc_walk, 0.00004);
  EXPECT_EQ(e.noise.gyr_walk, 2.0e-6);
}

// The keys and values of VINS-Mono's config/euroc/euroc_config.yaml, in its order, with its
// comments left out (loop_closure and the paths as upstream).
const char* const kVinsMonoEuroc = R"(%YAML:1.0

imu_topic: "/imu0"
image_topic: "/cam0/image_raw"
output_path: "/home/shaozu/output/"

model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters:
   k1: -2.917e-01
   k2: 8.228e-02
   p1: 5.333e-05
   p2: -1.578e-04
projection_parameters:
   fx: 4.616e+02
   fy: 4.603e+02
   cx: 3.630e+02
   cy: 2.481e+02

estimate_extrinsic: 0
extrinsicRotation: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [0.0148655429818, -0.999880929698, 0.00414029679422,
           0.999557249008, 0.0149672133247, 0.025715529948,
           -0.0257744366974, 0.00375618835797, 0.999660727178]
extrinsicTranslation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [-0.0216401454975,-0.064676986768, 0.00981073058949]

max_cnt: 150
min_dist: 30
freq: 10
F_threshold: 1.0
show_track: 1
equalize: 1
fisheye: 0

max_solver_time: 0.04
max_num_iterations: 8
keyframe_parallax: 10.0

acc_n: 0.08
gyr_n: 0.004
acc_w: 0.00004
gyr_w: 2.0e-6
g_norm: 9.81007

loop_closure: 1
load_previous_pose_graph: 0
fast_relocalization: 0
pose_graph_save_path: "/home/shaozu/output/pose_graph/"

estimate_td: 0
td: 0.0

rolling_shutter: 0
rolling_shutter_tr: 0

save_image: 1
visualize_imu_forward: 0
visualize_camera_size: 0.4
)";

TEST(VioConfig, VinsMonoEurocConfigLoadsUnchangedWithEveryValue) {
  test::TempDir dir;
  const VioConfig c = LoadVioConfig(Write(dir, kVinsMonoEuroc));
  // Camera.
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_EQ(c.camera->model, "radtan");
  EXPECT_EQ(c.camera->width, 752);
  EXPECT_EQ(c.camera->height, 480);
  EXPECT_EQ(c.camera->distortion, (std::vector<double>{-2.917e-01, 8.228e-02, 5.333e-05,
                                                       -1.578e-04}));
  EXPECT_EQ(c.camera->fx, 4.616e+02);
  EXPECT_EQ(c.camera->fy, 4.603e+02);
  EXPECT_EQ(c.camera->cx, 3.630e+02);
  EXPECT_EQ(c.camera->cy, 2.481e+02);
  // Extrinsic (re-orthonormalized: the file's matrix is a rotation to ~1e-11).
  ASSERT_TRUE(c.R_i_c && c.p_i_c);
  Eigen::Matrix3d R;
  R << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.0257744366974, 0.00375618835797, 0.999660727178;
  EXPECT_LT((*c.R_i_c - R).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(*c.p_i_c, Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949));
  EXPECT_FALSE(c.estimator.estimate_extrinsic);
  // Frontend.
  EXPECT_EQ(c.tracker.max_features, 150);
  EXPECT_EQ(c.tracker.min_distance_px, 30.0);
  EXPECT_EQ(c.freq_hz, 10.0);
  EXPECT_EQ(c.tracker.ransac.threshold_px, 1.0);
  EXPECT_TRUE(c.tracker.equalize);
  EXPECT_FALSE(c.tracker.backward_check);  // VINS-Mono has no flow_back
  // Estimator.
  EXPECT_EQ(c.estimator.max_solver_time_s, 0.04);
  EXPECT_EQ(c.estimator.max_num_iterations, 8);
  EXPECT_EQ(c.estimator.features.keyframe_parallax_px, 10.0);
  EXPECT_FALSE(c.estimator.realtime);  // not a VINS-Mono key: this program's default
  EXPECT_FALSE(c.estimator.estimate_td);
  EXPECT_EQ(c.estimator.td_s, 0.0);
  // IMU: VINS-Mono's per-sample values, kept apart from densities.
  EXPECT_EQ(c.noise.acc_n, 0.08);
  EXPECT_EQ(c.noise.gyr_n, 0.004);
  EXPECT_EQ(c.noise.acc_w, 0.00004);
  EXPECT_EQ(c.noise.gyr_w, 2.0e-6);
  EXPECT_FALSE(c.noise.acc_density || c.noise.gyr_density || c.noise.acc_walk ||
               c.noise.gyr_walk);
  EXPECT_EQ(c.estimator.imu.gravity_w, Eigen::Vector3d(0, 0, -9.81007));
  EXPECT_EQ(c.init.gravity_magnitude, 9.81007);
  // Everything without an effect here, in file order.
  EXPECT_EQ(c.ignored_keys,
            (std::vector<std::string>{"output_path", "camera_name", "show_track", "loop_closure", "load_previous_pose_graph",
                                      "fast_relocalization", "pose_graph_save_path",
                                      "rolling_shutter_tr", "save_image", "visualize_imu_forward",
                                      "visualize_camera_size"}));
  // The topics are read (mdevio_vio --bag, mdevio_node).
  EXPECT_EQ(c.imu_topic, "/imu0");
  EXPECT_EQ(c.image_topic, "/cam0/image_raw");
}

TEST(VioConfig, VinsFusionMonoConfigWithItsCameraFile) {
  test::TempDir dir;
  std::ofstream(dir.str() + "/cam0_pinhole.yaml") << R"(%YAML:1.0
---
model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters:
   k1: -0.2925
   k2: 0.0833
   p1: 2.46e-05
   p2: -1.18e-04
projection_parameters:
   fx: 461.70
   fy: 460.43
   cx: 363.22
   cy: 248.19
)";
  // VINS-Fusion's config/euroc/euroc_mono_imu_config.yaml keys (cam0_calib pointed at the
  // pinhole file).
  const VioConfig c = LoadVioConfig(Write(dir, R"(%YAML:1.0
imu: 1
num_of_cam: 1
imu_topic: "/imu0"
image0_topic: "/cam0/image_raw"
image1_topic: "/cam1/image_raw"
output_path: "~/output/"
cam0_calib: "cam0_pinhole.yaml"
cam1_calib: "cam1_mei.yaml"
image_width: 752
image_height: 480
estimate_extrinsic: 0
body_T_cam0: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0, -1, 0, -0.02,
          1, 0, 0, -0.06,
          0, 0, 1, 0.01,
          0, 0, 0, 1]
multiple_thread: 1
max_cnt: 150
min_dist: 30
freq: 10
F_threshold: 1.0
show_track: 1
flow_back: 1
max_solver_time: 0.04
max_num_iterations: 8
keyframe_parallax: 10.0
acc_n: 0.1
gyr_n: 0.01
acc_w: 0.001
gyr_w: 0.0001
g_norm: 9.81007
estimate_td: 0
td: 0.0
load_previous_pose_graph: 0
pose_graph_save_path: "~/output/pose_graph/"
save_image: 1
)"));
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_EQ(c.camera->fx, 461.70);
  EXPECT_EQ(c.camera->cy, 248.19);
  EXPECT_EQ(c.camera->distortion[3], -1.18e-04);
  EXPECT_NE(c.camera->source.find("cam0_pinhole.yaml"), std::string::npos);
  ASSERT_TRUE(c.R_i_c && c.p_i_c);
  EXPECT_EQ((*c.R_i_c)(0, 1), -1.0);
  EXPECT_EQ((*c.R_i_c)(1, 0), 1.0);
  EXPECT_EQ(*c.p_i_c, Eigen::Vector3d(-0.02, -0.06, 0.01));
  EXPECT_TRUE(c.tracker.backward_check);
  EXPECT_EQ(c.freq_hz, 10.0);
  EXPECT_EQ(c.noise.acc_n, 0.1);
  EXPECT_EQ(c.noise.gyr_w, 0.0001);
  EXPECT_EQ(c.ignored_keys,
            (std::vector<std::string>{"image1_topic", "output_path", "cam1_calib", "multiple_thread", "show_track",
                                      "load_previous_pose_graph", "pose_graph_save_path",
                                      "save_image"}));
  EXPECT_TRUE(c.imu_topic.has_value());
  EXPECT_TRUE(c.image_topic.has_value());  // image0_topic
}

// VINS-Mono's camera factory compares the model name without regard to case.
TEST(VioConfig, ModelTypeIsCaseInsensitive) {
  test::TempDir dir;
  const std::string proj = "\nimage_width: 640\nimage_height: 480\n"
      "projection_parameters: {fx: 400, fy: 401, cx: 320, cy: 240}\n";
  EXPECT_EQ(LoadVioConfig(Write(dir, "model_type: Pinhole" + proj)).camera->model, "radtan");
  const std::string kb = "\nimage_width: 640\nimage_height: 480\n"
      "projection_parameters: {k2: 0, k3: 0, k4: 0, k5: 0, mu: 280, mv: 281, u0: 320, v0: 240}\n";
  EXPECT_EQ(LoadVioConfig(Write(dir, "model_type: kannala_brandt" + kb)).camera->model,
            "equidistant");
  ExpectError("model_type: mei\n", "'model_type': MEI");
}

TEST(VioConfig, KannalaBrandtProjectionParameters) {
  test::TempDir dir;
  const VioConfig c = LoadVioConfig(Write(dir, R"(model_type: KANNALA_BRANDT
image_width: 640
image_height: 480
projection_parameters: {k2: 0.01, k3: -0.002, k4: 0.0003, k5: -0.00004, mu: 280.5, mv: 281.5,
                        u0: 320.5, v0: 240.5}
)"));
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_EQ(c.camera->model, "equidistant");
  EXPECT_EQ(c.camera->distortion, (std::vector<double>{0.01, -0.002, 0.0003, -0.00004}));
  EXPECT_EQ(c.camera->fx, 280.5);
  EXPECT_EQ(c.camera->fy, 281.5);
  EXPECT_EQ(c.camera->cx, 320.5);
  EXPECT_EQ(c.camera->cy, 240.5);
}

TEST(VioConfig, KalibrNoiseKeysAreDensities) {
  test::TempDir dir;
  const VioConfig c = LoadVioConfig(Write(dir, "accelerometer_noise_density: 0.002\n"
                                               "gyroscope_noise_density: 0.00017\n"
                                               "accelerometer_random_walk: 0.003\n"
                                               "gyroscope_random_walk: 1.9e-5\n"));
  EXPECT_FALSE(c.noise.any_vins());
  ImuNoiseParams p;
  datasets::ImuCalibration seq;  // states nothing: every value from the file
  ResolveImuNoise(c.noise, seq, 0.005, "f.yaml", "seq", &p);
  EXPECT_EQ(p.acc_n, 0.002);
  EXPECT_EQ(p.gyr_n, 0.00017);
  EXPECT_EQ(p.acc_w, 0.003);
  EXPECT_EQ(p.gyr_w, 1.9e-5);
}

TEST(VioConfig, NoiseResolutionConvertsVinsKeysAndFallsBackToTheSequence) {
  ImuNoiseConfig n;
  n.acc_n = 0.08;       // VINS-Mono per sample
  n.gyr_walk = 2.0e-5;  // Kalibr density
  datasets::ImuCalibration seq;
  seq.acc_n = 1;  // never used: the file gives acc_n
  seq.gyr_n = 1.7e-4;
  seq.acc_w = 3e-3;
  seq.gyr_w = 1;  // never used: the file gives gyroscope_random_walk
  ImuNoiseParams p;
  const std::string line = ResolveImuNoise(n, seq, 0.005, "f.yaml", "seq", &p);
  EXPECT_DOUBLE_EQ(p.acc_n, 0.08 * std::sqrt(0.0025));
  EXPECT_EQ(p.gyr_n, 1.7e-4);
  EXPECT_EQ(p.acc_w, 3e-3);
  EXPECT_EQ(p.gyr_w, 2.0e-5);
  EXPECT_NE(line.find("acc_n 0.08 per sample"), std::string::npos) << line;
  EXPECT_NE(line.find("(sequence)"), std::string::npos) << line;
  EXPECT_DOUBLE_EQ(VinsRandomWalkToDensity(4e-5, 0.005), 4e-5 * std::sqrt(0.005));
  // A sequence without noise (TartanGround) and no key: the error names the file and the keys.
  datasets::ImuCalibration none;
  try {
    ResolveImuNoise(ImuNoiseConfig{}, none, 0.005, "f.yaml", "seq", &p);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("f.yaml: key 'accelerometer_noise_density'"),
              std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("acc_n"), std::string::npos) << e.what();
  }
  // A VINS-Mono key needs the IMU period.
  EXPECT_THROW(ResolveImuNoise(n, seq, 0.0, "f.yaml", "seq", &p), std::runtime_error);
}

TEST(VioConfig, VinsKeysThatChangeMeaningOrConflictAreErrors) {
  ExpectError("acc_n: 0.08\naccelerometer_noise_density: 0.002\n",
              "'acc_n': the same noise is also given as 'accelerometer_noise_density'");
  ExpectError("gyroscope_random_walk: 1e-5\ngyr_w: 2e-6\n", "'gyr_w'");
  ExpectError("body_T_cam0: {data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}\n"
              "extrinsicRotation: {data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
              "extrinsicTranslation: {data: [0, 0, 0]}\n",
              "'body_T_cam0'");
  ExpectError("body_T_cam0: {data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]}\n",
              "'body_T_cam0': the last row");
  ExpectError("imu: 0\n", "'imu'");
  ExpectError("num_of_cam: 2\n", "'num_of_cam'");
  ExpectError("fisheye: 1\n", "'fisheye'");
  ExpectError("rolling_shutter: 1\n", "'rolling_shutter'");
  ExpectError("freq: -1\n", "'freq'");
  ExpectError("model_type: MEI\n", "'model_type': MEI");
  ExpectError("mirror_parameters: {xi: 1.0}\n", "'mirror_parameters'");
  // Keys of neither VINS-Mono nor this program stay errors.
  ExpectError("imu_topics: /imu0\n", "'imu_topics': unknown key");
  ExpectError("accelerometer_noise: 0.1\n", "'accelerometer_noise': unknown key");
  ExpectError("cam0_calib: missing_cam.yaml\n", "missing_cam.yaml: cannot open");
}

TEST(VioConfig, CameraFileErrorsNameTheCameraFile) {
  test::TempDir dir;
  const std::string cam = dir.str() + "/cam0_mei.yaml";
  std::ofstream(cam) << "%YAML:1.0\n---\nmodel_type: MEI\nimage_width: 752\n";
  try {
    LoadVioConfig(Write(dir, "cam0_calib: cam0_mei.yaml\n"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(cam + ": key 'model_type': MEI"), std::string::npos)
        << e.what();
  }
  std::ofstream(cam) << "model_type: PINHOLE\nimage_width: 752\nimage_height: 480\n"
                        "projection_parameters: {fx: 1, fy: 1, cx: 1, cy: 1}\nfreq: 3\n";
  try {
    LoadVioConfig(Write(dir, "cam0_calib: cam0_mei.yaml\n"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(cam + ": key 'freq'"), std::string::npos) << e.what();
  }
  std::ofstream(cam) << "model_type: PINHOLE\nimage_width: 752\nimage_height: 480\n"
                        "projection_parameters: {fx: 1, fy: 1, cx: 1, cy: 1}\n";
  ExpectError("cam0_calib: " + cam + "\nimage_width: 640\n", "'image_width': differs");
}

// VINS-Mono's rule on a 20 Hz camera with freq 10: the first image starts the clock, then every
// second frame is published.
TEST(PublishRateGate, HalvesA20HzStreamAtFreq10) {
  PublishRateGate gate(10.0);
  std::vector<int> published;
  for (int k = 0; k < 200; ++k)
    if (gate.Accept(1000000000LL + k * 50000000LL)) published.push_back(k);
  ASSERT_EQ(published.size(), 99u);
  for (size_t i = 0; i < published.size(); ++i) EXPECT_EQ(published[i], 2 + 2 * int(i));
}

TEST(PublishRateGate, FollowsTheTargetRateOnAJitteredStream) {
  // 30 Hz with +-3 ms jitter, freq 12 over 60 s: about 12 frames per second.
  PublishRateGate gate(12.0);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> jitter(-3000000, 3000000);
  int n = 0;
  for (int k = 0; k < 1800; ++k)
    n += gate.Accept(5000000000LL + k * 33333333LL + jitter(rng)) ? 1 : 0;
  EXPECT_NEAR(n / 60.0, 12.0, 0.5);
}

TEST(PublishRateGate, ZeroPublishesEveryFrameAndAGapRestartsTheClock) {
  PublishRateGate all(0.0);
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(all.Accept(k * 50000000LL));
  PublishRateGate gate(20.0);  // at the camera rate: all but the first image
  EXPECT_FALSE(gate.Accept(0));
  for (int k = 1; k < 10; ++k) EXPECT_TRUE(gate.Accept(k * 50000000LL)) << k;
  // 2 s without images: the next one only restarts the clock, the one after is published.
  EXPECT_FALSE(gate.Accept(2450000000LL));
  EXPECT_TRUE(gate.Accept(2500000000LL));
}

TEST(VioConfig, EmptyFileGivesDefaults) {
  test::TempDir dir;
  const VioConfig c = LoadVioConfig(Write(dir, ""));
  EXPECT_FALSE(c.camera.has_value());
  EXPECT_FALSE(c.R_i_c.has_value());
  EXPECT_EQ(c.estimator.window_size, backend::EstimatorOptions{}.window_size);
}

TEST(VioConfig, DiftEdgeAndMdiGateKeysReachTheirOptions) {
  test::TempDir dir;
  const VioConfig d = LoadVioConfig(Write(dir, ""));
  EXPECT_EQ(d.tracker.occlusion_edges.ratio, 0.0);  // off: the paper's DIFT
  EXPECT_TRUE(d.estimator.depth.mdi_gate);  // on: not the paper's MDI (docs/depth.md)
  const VioConfig c =
      LoadVioConfig(Write(dir, "dift_edge_ratio: 0.2\ndift_edge_radius: 5\nmdi_gate: 0\n"));
  EXPECT_EQ(c.tracker.occlusion_edges.ratio, 0.2);
  EXPECT_EQ(c.tracker.occlusion_edges.radius_px, 5);
  EXPECT_FALSE(c.estimator.depth.mdi_gate);
}

TEST(VioConfig, BadFilesAndValuesNameTheFileAndKey) {
  ExpectError("max_cnt: 150\nmax_cntt: 3\n", "'max_cntt': unknown key");
  ExpectError("max_cnt: -3\n", "'max_cnt'");
  ExpectError("max_cnt: 2.5\n", "'max_cnt'");
  ExpectError("acc_n: .nan\n", "'acc_n'");
  ExpectError("acc_n: -0.1\n", "'acc_n'");
  ExpectError("acc_n: fast\n", "'acc_n': must be a number");
  ExpectError("estimate_extrinsic: 2\n", "'estimate_extrinsic'");
  ExpectError("estimate_td: 3\n", "'estimate_td'");
  ExpectError("td: 0.5\n", "'td'");
  ExpectError("max_bridge_s: -1\n", "'max_bridge_s'");
  ExpectError("realtime: 2\n", "'realtime'");
  ExpectError("min_features_for_outlier_check: 0\n", "'min_features_for_outlier_check'");
  ExpectError("bridge_velocity_sigma: 0\n", "'bridge_velocity_sigma'");
  ExpectError("bridge_velocity_sigma_growth: -1\n", "'bridge_velocity_sigma_growth'");
  ExpectError("linear_solver: CHOLESKY\n", "'linear_solver'");
  ExpectError("linear_solver: [DENSE_SCHUR]\n", "'linear_solver': must be a string");
  ExpectError("model_type: FISHEYE\n", "'model_type'");
  ExpectError("extrinsicRotation: {data: [1, 0, 0, 0, 1, 0, 0, 0, 2]}\n"
              "extrinsicTranslation: {data: [0, 0, 0]}\n",
              "'extrinsicRotation': is not a rotation");
  ExpectError("extrinsicRotation: {data: [1, 0, 0]}\n", "'extrinsicRotation'");
  ExpectError("extrinsicRotation: {data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n",
              "extrinsicRotation and extrinsicTranslation together");
  ExpectError("image_width: 752\n", "together");
  ExpectError("projection_parameters: {fx: 400, fy: 400, cx: 300}\n",
              "'projection_parameters.cy': missing");
  ExpectError("dift_edge_ratio: -0.1\n", "'dift_edge_ratio'");
  ExpectError("dift_edge_ratio: 11\n", "'dift_edge_ratio': must be in [0, 10]");
  ExpectError("dift_edge_radius: 0\n", "'dift_edge_radius'");
  ExpectError("dift_edge_radius: 21\n", "'dift_edge_radius': must be in [1, 20] px");
  ExpectError("mdi_gate: 2\n", "'mdi_gate'");
  ExpectError("max_cnt: [1, 2\n", "YAML parse error");
  ExpectError("- 1\n- 2\n", "must be a YAML map");
  try {
    LoadVioConfig("/nonexistent/dir/config.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/config.yaml: cannot open"),
              std::string::npos);
  }
}

// Found by fuzzing (tests/fuzz/regressions/vio_config/): integer keys beyond int were cast with
// undefined behaviour (UBSan: "1e+300 is outside the range of representable values of type
// 'int'").
TEST(VioConfig, IntegerKeysBeyondIntAreErrors) {
  ExpectError("max_cnt: 1e300\n", "'max_cnt': must be at most 2147483647");
  ExpectError("window_size: 3000000000\n", "'window_size': must be at most");
  ExpectError("image_width: 2147483648\nimage_height: 480\n", "'image_width': must be at most");
  test::TempDir dir;
  EXPECT_EQ(LoadVioConfig(Write(dir, "max_cnt: 2147483647\n")).tracker.max_features, 2147483647);
}

}  // namespace
}  // namespace mdevio::vio
