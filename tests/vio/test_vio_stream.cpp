// VioStream (the node's VIO): frames wait for their IMU, so the outputs do not depend on how the
// image and IMU streams interleave (which a ROS node does not control).
#include "vio_stream.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "camera_from_calibration.h"
#include "vio_config.h"
#include "vio_input.h"

namespace mdevio::vio {
namespace {

struct Fixture {
  VioInput input;  // images rendered on demand
  VioConfig config;
};

const Fixture& Data() {
  static const Fixture f = [] {
    Fixture f;
    f.input = InputFromSimulator("rich_handheld", 1, 4.0, "");
    f.config = LoadVioConfig(std::string(MDEVIO_SOURCE_DIR) + "/config/sim_default.yaml");
    f.config.camera = CameraConfigFromCalibration(f.input.camera, "simulator");
    f.config.R_i_c = f.input.camera.T_b_c.rotation();
    f.config.p_i_c = f.input.camera.T_b_c.translation();
    f.config.noise.acc_density = f.input.imu.acc_n;
    f.config.noise.gyr_density = f.input.imu.gyr_n;
    f.config.noise.acc_walk = f.input.imu.acc_w;
    f.config.noise.gyr_walk = f.input.imu.gyr_w;
    return f;
  }();
  return f;
}

// Every frame, rendered once per process (only the interleaving test needs them all).
const std::vector<cv::Mat>& Images() {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> v;
    for (size_t k = 0; k < Data().input.frame_t_ns.size(); ++k) v.push_back(Data().input.image(k));
    return v;
  }();
  return images;
}

// Feeds the streams with the IMU `imu_lead_ns` ahead of the images (negative: behind),
// processing after every message; then the rest of the IMU and the end of the stream.
std::vector<VioStreamOutput> RunStream(int64_t imu_lead_ns) {
  const Fixture& d = Data();
  VioStream s(d.config, "sim_default.yaml");
  std::vector<VioStreamOutput> out;
  auto take = [&out](std::vector<VioStreamOutput> o) { out.insert(out.end(), o.begin(), o.end()); };
  size_t i = 0;
  for (size_t k = 0; k < Images().size(); ++k) {
    const int64_t t = d.input.frame_t_ns[k];
    while (i < d.input.imu_samples.size() && d.input.imu_samples[i].t_ns <= t + imu_lead_ns) {
      EXPECT_TRUE(s.AddImu(d.input.imu_samples[i++]));
      take(s.Process());
    }
    EXPECT_TRUE(s.AddImage(t, Images()[k]));
    take(s.Process());
  }
  while (i < d.input.imu_samples.size()) s.AddImu(d.input.imu_samples[i++]);
  take(s.Process(true));
  EXPECT_EQ(s.waiting_frames(), 0u);
  // The processed IMU is erased as the stream goes on (a live node runs for hours).
  EXPECT_LT(s.buffered_imu(), d.input.imu_samples.size() / 2);
  return out;
}

TEST(VioStream, TheInterleavingOfTheStreamsDoesNotChangeTheResult) {
  const std::vector<VioStreamOutput> a = RunStream(1000000000LL);   // IMU 1 s ahead
  const std::vector<VioStreamOutput> b = RunStream(-500000000LL);   // IMU 0.5 s behind
  const std::vector<VioStreamOutput> c = RunStream(0);
  ASSERT_EQ(a.size(), Images().size());  // every frame went to the estimator
  int initialized = 0;
  for (const auto* other : {&b, &c}) {
    ASSERT_EQ(other->size(), a.size());
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ((*other)[k].t_ns, a[k].t_ns);
      ASSERT_EQ((*other)[k].initialized, a[k].initialized) << k;
      ASSERT_EQ((*other)[k].state.p_w_b, a[k].state.p_w_b) << k;  // bit for bit
      ASSERT_EQ((*other)[k].state.q_w_b.coeffs(), a[k].state.q_w_b.coeffs()) << k;
    }
  }
  for (const auto& o : a) initialized += o.initialized ? 1 : 0;
  EXPECT_GT(initialized, static_cast<int>(a.size()) / 2);  // it did initialize and track
}

TEST(VioStream, AFrameWaitsForItsImuAndOutOfOrderMessagesAreDropped) {
  const Fixture& d = Data();
  VioStream s(d.config, "sim_default.yaml");
  for (const ImuSample& m : d.input.imu_samples)
    if (m.t_ns <= d.input.frame_t_ns[0]) s.AddImu(m);
  const cv::Mat image = d.input.image(0);
  ASSERT_TRUE(s.AddImage(d.input.frame_t_ns[0], image));
  EXPECT_FALSE(s.AddImage(d.input.frame_t_ns[0], image));  // same stamp
  EXPECT_FALSE(s.AddImu(d.input.imu_samples[0]));                 // back in time
  EXPECT_TRUE(s.Process().empty());  // IMU not yet 2 max_abs_td past the frame
  EXPECT_EQ(s.waiting_frames(), 1u);
  for (const ImuSample& m : d.input.imu_samples)
    if (m.t_ns > d.input.frame_t_ns[0]) s.AddImu(m);
  EXPECT_EQ(s.Process().size(), 1u);
  EXPECT_EQ(s.waiting_frames(), 0u);
}

// A frame of another size than the calibration's is dropped and counted; the stream goes on.
TEST(VioStream, AFrameOfTheWrongSizeIsDroppedAndCounted) {
  const Fixture& d = Data();
  VioStream s(d.config, "sim_default.yaml");
  for (const ImuSample& m : d.input.imu_samples) s.AddImu(m);
  const cv::Mat image = d.input.image(0);
  cv::Mat half;
  cv::resize(image, half, cv::Size(image.cols / 2, image.rows / 2));
  EXPECT_FALSE(s.AddImage(d.input.frame_t_ns[0], half));
  EXPECT_EQ(s.frames_of_wrong_size(), 1);
  EXPECT_EQ(s.waiting_frames(), 0u);
  EXPECT_TRUE(s.AddImage(d.input.frame_t_ns[1], d.input.image(1)));
  EXPECT_EQ(s.Process().size(), 1u);
  EXPECT_EQ(s.frames_of_wrong_size(), 1);
}

TEST(VioStream, NeedsTheCalibrationInTheConfigurationAndNoDepthVariant) {
  VioConfig c = Data().config;
  c.camera.reset();
  EXPECT_THROW(VioStream(c, "x.yaml"), std::runtime_error);
  c = Data().config;
  c.R_i_c.reset();
  c.p_i_c.reset();
  EXPECT_THROW(VioStream(c, "x.yaml"), std::runtime_error);
  c = Data().config;
  c.variant = Variant::kDrMdi;
  ApplyVariant(&c);
  try {
    VioStream s(c, "x.yaml");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("needs depth maps"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mdevio::vio
