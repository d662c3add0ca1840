// The hard cases of the suite do what docs/simulator.md says they do: long and slow, blank
// stretches, a gentle start, dim blurred images. (Presets could silently drift otherwise.)
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace mdevio::sim {
namespace {

// Texture contrast at the scales KLT uses [DN]: std of a band-pass image (Gaussian sigma 2
// minus sigma 8), which removes the sensor noise and the smooth vignetting and shading.
double BandPassContrast(const cv::Mat& image) {
  cv::Mat f, fine, coarse;
  image.convertTo(f, CV_32F);
  cv::GaussianBlur(f, fine, cv::Size(0, 0), 2.0);
  cv::GaussianBlur(f, coarse, cv::Size(0, 0), 8.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(fine - coarse, mean, stddev);
  return stddev[0];
}

TEST(SuiteClaims, LongGroundRunIsLongSlowAndMostlyConstantVelocity) {
  const Scenario s = MakeSuiteScenario("long_ground_10hz");
  EXPECT_EQ(s.camera_rate_hz, 10.0);
  EXPECT_GE(s.trajectory->duration_s(), 300.0);
  double length = 0, steady = 0, samples = 0;
  TrajectoryState prev = s.trajectory->Evaluate(0);
  for (double t = 0.05; t <= s.trajectory->duration_s(); t += 0.05) {
    const TrajectoryState st = s.trajectory->Evaluate(t);
    length += (st.p_w_b - prev.p_w_b).norm();
    // Horizontal acceleration only: the gait's vertical bobbing is always there.
    if (st.a_w.head<2>().norm() < 0.02) steady += 1;
    samples += 1;
    prev = st;
  }
  EXPECT_GT(length, 280.0);
  EXPECT_GT(steady / samples, 0.8) << "fraction of time at constant horizontal velocity";
}

TEST(SuiteClaims, GentleStartHasLittleExcitationForFourSeconds) {
  const Scenario s = MakeSuiteScenario("gentle_start");
  double v_early = 0, w_early = 0, v_late = 0, w_late = 0;
  for (double t = 0; t < 4.0; t += 0.01) {
    const TrajectoryState st = s.trajectory->Evaluate(t);
    v_early = std::max(v_early, st.v_w.norm());
    w_early = std::max(w_early, st.w_b.norm());
  }
  for (double t = 8.0; t < 25.0; t += 0.01) {
    const TrajectoryState st = s.trajectory->Evaluate(t);
    v_late = std::max(v_late, st.v_w.norm());
    w_late = std::max(w_late, st.w_b.norm());
  }
  EXPECT_LT(v_early, 0.05);
  EXPECT_LT(w_early, 0.05);
  EXPECT_GT(v_late, 20 * v_early);
  EXPECT_GT(w_late, 20 * w_early);
}

TEST(SuiteClaims, BlankWallsAreNearlyUniformWhereTheDocsSaySo) {
  SimulatedSequence seq(MakeSuiteScenario("blank_walls"));
  const double rate = seq.scenario().camera_rate_hz;
  auto frame_at = [&](double t) { return seq.RenderFrame(static_cast<size_t>(std::lround(t * rate))); };
  const double rich = BandPassContrast(frame_at(1.0).image);
  RecordProperty("band_pass_dn_rich", std::to_string(rich));
  EXPECT_GT(rich, 8.0) << "rich view at the start";  // measured 15.5 DN (seed 1)
  for (double t : {6.5, 15.5, 24.5}) {
    const double blank = BandPassContrast(frame_at(t).image);
    RecordProperty("band_pass_dn_t" + std::to_string(static_cast<int>(t)), std::to_string(blank));
    EXPECT_LT(blank, 0.5) << "t = " << t;  // measured 0.271-0.275 DN (seed 1)
    EXPECT_LT(blank, 0.05 * rich) << "t = " << t;
  }
}

TEST(SuiteClaims, DimFastBlurIsDarkerAndBlurredComparedToRichHandheld) {
  SuiteOptions o;
  o.duration_s = 3.0;
  SimulatedSequence dim(MakeSuiteScenario("dim_fast_blur", o)), rich(MakeSuiteScenario("rich_handheld", o));
  cv::Scalar dim_mean, rich_mean, sd;
  double dim_sharp = 0, rich_sharp = 0;
  for (size_t k : {10u, 30u, 50u}) {
    const cv::Mat a = dim.RenderFrame(k).image, b = rich.RenderFrame(k).image;
    cv::meanStdDev(a, dim_mean, sd);
    cv::meanStdDev(b, rich_mean, sd);
    EXPECT_LT(dim_mean[0], 0.6 * rich_mean[0]);
    // Sharpness: mean gradient magnitude of the denoised image, per unit brightness.
    auto sharp = [](const cv::Mat& img, double mean) {
      cv::Mat f, gx, gy, mag;
      cv::GaussianBlur(img, f, cv::Size(5, 5), 1.0);
      cv::Sobel(f, gx, CV_32F, 1, 0);
      cv::Sobel(f, gy, CV_32F, 0, 1);
      cv::magnitude(gx, gy, mag);
      return cv::mean(mag)[0] / mean;
    };
    dim_sharp += sharp(a, dim_mean[0]);
    rich_sharp += sharp(b, rich_mean[0]);
  }
  EXPECT_LT(dim_sharp, 0.8 * rich_sharp);
  EXPECT_GT(dim.scenario().sensor.exposure_s, 0.0);
  EXPECT_GT(dim.scenario().sensor.blur_subframes, 1);
}

}  // namespace
}  // namespace mdevio::sim
