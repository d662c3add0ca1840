// The KLT tracker on real EuRoC images (the first 95 frames of V1_01_easy, cam0, in
// ../shared/data/euroc_micro; skipped when absent) with the real radtan calibration: features per
// frame, track lengths, forward-backward consistency of the tracks on the raw images, and that
// every normalized point projects back to its pixel through the distortion.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video/tracking.hpp>

#include "mdevio/frontend/klt_tracker.h"

namespace mdevio {
namespace {

namespace fs = std::filesystem;

TEST(TrackerOnEuroc, RealImagesTrackConsistently) {
  const fs::path dir = fs::path(MDEVIO_SHARED_DATA) / "euroc_micro/mav0/cam0/data";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "reference data not found at " << dir;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 90u);

  // cam0/sensor.yaml of EuRoC.
  CameraConfig c;
  c.model = "radial-tangential";
  c.width = 752;
  c.height = 480;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  c.source = "EuRoC cam0";
  auto camera = std::shared_ptr<const CameraModel>(CreateCameraModel(c));
  KltTracker tracker(KltTrackerOptions{}, camera);

  cv::Mat prev_img;
  std::map<std::int64_t, Eigen::Vector2d> prev_px;
  std::vector<double> fb_err, reproj_err;
  double n_features = 0;
  int max_len = 0, frames = 0;
  for (const fs::path& f : files) {
    const cv::Mat img = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << f;
    const std::int64_t t_ns = std::stoll(f.stem().string());
    const FeatureFrame& frame = tracker.TrackFrame(t_ns, img);
    n_features += frame.features.size();
    std::vector<cv::Point2f> cur, back, start;
    std::map<std::int64_t, Eigen::Vector2d> now;
    for (const TrackedFeature& x : frame.features) {
      now[x.id] = x.pixel;
      max_len = std::max(max_len, x.track_length);
      Eigen::Vector2d px;
      ASSERT_TRUE(camera->Project(x.normalized_point, &px));
      reproj_err.push_back((px - x.pixel).norm());
      if (x.track_length >= 2) {
        cur.emplace_back(static_cast<float>(x.pixel.x()), static_cast<float>(x.pixel.y()));
        const Eigen::Vector2d p = prev_px.at(x.id);
        start.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      }
    }
    if (!cur.empty()) {
      // Independent check on the raw images: LK from the new position back to the old frame.
      std::vector<unsigned char> st;
      std::vector<float> err;
      back = start;
      cv::calcOpticalFlowPyrLK(img, prev_img, cur, back, st, err, cv::Size(21, 21), 3,
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01),
                               cv::OPTFLOW_USE_INITIAL_FLOW);
      for (std::size_t i = 0; i < cur.size(); ++i)
        if (st[i]) fb_err.push_back(std::hypot(back[i].x - start[i].x, back[i].y - start[i].y));
    }
    prev_px.swap(now);
    prev_img = img;
    ++frames;
  }
  std::sort(fb_err.begin(), fb_err.end());
  const double median = fb_err[fb_err.size() / 2], p95 = fb_err[fb_err.size() * 95 / 100];
  std::cout << "[measured] EuRoC V1_01 first " << frames << " frames: " << n_features / frames
            << " features/frame, longest track " << max_len << ", forward-backward median " << median
            << " px, 95th " << p95 << " px over " << fb_err.size() << " tracks\n";
  EXPECT_GE(n_features / frames, 130.0);
  EXPECT_GE(max_len, 60);  // the platform barely moves: tracks live long
  EXPECT_LT(median, 0.1);
  EXPECT_LT(p95, 0.5);
  EXPECT_LT(*std::max_element(reproj_err.begin(), reproj_err.end()), 1e-6);
}

}  // namespace
}  // namespace mdevio
