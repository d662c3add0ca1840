// The KLT tracker on the simulator's sequences (mdevio::simulator): tracking error against the
// ground-truth projection of the same scene point, outlier fraction after RANSAC, features per
// frame and track lengths on rich and low texture, and what DIFT with the simulated stable
// network changes on low texture. Short prefixes of the sequences keep the run to seconds.
// The measurement lives in examples/frontend_suite/tracking_stats.h, which also produces the
// whole-suite table of docs/frontend.md (frontend_suite_stats).
#include <cstddef>
#include <iomanip>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "frontend_suite/tracking_stats.h"

namespace mdevio {
namespace {

using examples::DepthUse;
using examples::SequenceResult;
using examples::TrackingStats;
using examples::VariantSpec;

SequenceResult RunPrefix(const std::string& name, double duration_s, const std::vector<VariantSpec>& specs) {
  sim::SuiteOptions so;
  so.duration_s = duration_s;
  so.shared_data_dir = MDEVIO_SHARED_DATA;
  return examples::RunSuiteSequence(name, so, specs);
}

void Print(const TrackingStats& s) {
  std::cout << "[measured] " << std::left << std::setw(16) << s.sequence << std::setw(26) << s.variant
            << std::right << std::fixed << std::setprecision(3) << " frames " << s.frames
            << "  features/frame " << std::setprecision(1) << s.features_per_frame
            << "  mean track length " << s.mean_track_length << "  checked " << s.checked
            << std::setprecision(3) << "  median " << s.median_px << " px  p95 " << s.p95_px
            << " px  outliers(>1px) " << 100.0 * s.outlier_fraction << "%\n";
}

constexpr double kSeconds = 3.0;  // 61 frames at 20 Hz

// Suite seed 1, deterministic (the images' noise is seeded): measured rich_handheld 150.0
// features/frame, 8305 checked, median 0.078 px, p95 0.29 px, 0.55% outliers, track length 12.2;
// lowtex_corridor 66.5 features/frame, track length 4.1 (0.34 of rich), 12.4% outliers; DIFT
// variants 59.4-63.1 features/frame (>= 0.89 of baseline), median <= 0.161 px.
// Suite seeds 2-5 (checked once; a seed redraws trajectories and textures, not only noise):
// seeds 3 and 5 pass (rich features/frame down to 137.9, 1.15x; median <= 0.100 px, p95 <= 0.49
// px, outliers <= 1.9%); seed 4 fails low/rich track length (3.6 vs 6.6: 0.55 > 0.5), and seed 2's
// rich_handheld breaks in its first 3 s (track length 2.2, p95 53 px, 12.8% outliers; reported).
TEST(TrackerOnSimulator, RichVsLowTextureAccuracyTrackLengthsAndDift) {
  const TrackingStats rich = RunPrefix("rich_handheld", kSeconds, {{"baseline"}}).stats[0];
  Print(rich);
  ASSERT_GE(rich.frames, 55);
  EXPECT_GE(rich.checked, 50 * rich.frames);
  EXPECT_LT(rich.median_px, 0.5);
  EXPECT_LT(rich.p95_px, 2.0);
  EXPECT_LT(rich.outlier_fraction, 0.05);
  EXPECT_GE(rich.features_per_frame, 120.0);

  const SequenceResult low_result =
      RunPrefix("lowtex_corridor", kSeconds,
          {{"baseline"},
           {"Inverse DIFT (latest map)", DepthUse::kDiftLatest, DiftVariant::kInverse},
           {"Inverse DIFT (same frame)", DepthUse::kDiftSameFrame, DiftVariant::kInverse},
           {"Metric DIFT (latest map)", DepthUse::kDiftLatest, DiftVariant::kMetric},
           {"baseline, CLAHE off", DepthUse::kNone, DiftVariant::kInverse, false},
           {"Inverse DIFT, CLAHE off", DepthUse::kDiftLatest, DiftVariant::kInverse, false}});
  const std::vector<TrackingStats>& low = low_result.stats;
  Print(low[0]);
  // Low texture: corners on faint structure and noise, which do not last.
  EXPECT_LT(low[0].mean_track_length, 0.5 * rich.mean_track_length);
  EXPECT_GT(low[0].outlier_fraction, rich.outlier_fraction);
  if (!low_result.has_networks) GTEST_SKIP() << "simulator built without simulated_depth_network: no DIFT";
  for (std::size_t i = 1; i < low.size(); ++i) Print(low[i]);
  // Measured, not assumed: the numbers are printed (docs/frontend.md); DIFT must keep tracking.
  for (std::size_t i = 1; i < low.size(); ++i) {
    EXPECT_GT(low[i].features_per_frame, 0.5 * low[0].features_per_frame);
    EXPECT_LT(low[i].median_px, 1.0);
  }
}

}  // namespace
}  // namespace mdevio
