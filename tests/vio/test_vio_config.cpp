// The VIO programs' YAML configuration: VINS-Mono keys map onto the option structs, and every
// bad file or value is an error naming the file and the key.
#include "vio_config.h"

#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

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
  EXPECT_DOUBLE_EQ(*c.acc_n, 0.08);
  EXPECT_DOUBLE_EQ(*c.gyr_w, 2.0e-6);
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
  }
}

TEST(VioConfig, EmptyFileGivesDefaults) {
  test::TempDir dir;
  const VioConfig c = LoadVioConfig(Write(dir, ""));
  EXPECT_FALSE(c.camera.has_value());
  EXPECT_FALSE(c.R_i_c.has_value());
  EXPECT_EQ(c.estimator.window_size, backend::EstimatorOptions{}.window_size);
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

}  // namespace
}  // namespace mdevio::vio
