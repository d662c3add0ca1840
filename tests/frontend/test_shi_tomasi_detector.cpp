// The buffer-reusing Shi-Tomasi detector against cv::goodFeaturesToTrack, the reference it
// re-implements: the same corners, strongest first, with and without a mask.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "mdevio/frontend/shi_tomasi_detector.h"

namespace mdevio {
namespace {

cv::Mat Texture(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(size, CV_32FC1, cv::Scalar(0));
  for (int scale : {1, 4, 16}) {
    cv::Mat small(size.height / scale, size.width / scale, CV_32FC1), up;
    rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::resize(small, up, size, 0, 0, cv::INTER_CUBIC);
    acc += up;
  }
  cv::GaussianBlur(acc, acc, cv::Size(0, 0), 1.5);
  cv::normalize(acc, acc, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  acc.convertTo(out, CV_8UC1);
  return out;
}

// Fraction of `a` that has a corner of `b` within 0.5 px.
double Overlap(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  int hit = 0;
  for (const auto& p : a) {
    for (const auto& q : b) {
      if (std::hypot(p.x - q.x, p.y - q.y) < 0.5) {
        ++hit;
        break;
      }
    }
  }
  return a.empty() ? 1.0 : static_cast<double>(hit) / a.size();
}

TEST(ShiTomasiDetector, MatchesGoodFeaturesToTrack) {
  ShiTomasiDetector detector(ShiTomasiOptions{0.01, 30.0, 3});
  std::vector<cv::Point2f> mine, ref;
  for (int seed = 1; seed <= 4; ++seed) {
    const cv::Mat img = Texture(cv::Size(752, 480), seed);
    cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(255));
    if (seed % 2 == 0) {  // a VINS-style mask: existing tracks blank out discs
      cv::RNG rng(seed);
      for (int i = 0; i < 80; ++i)
        cv::circle(mask, cv::Point(rng.uniform(0, 752), rng.uniform(0, 480)), 30, cv::Scalar(0), cv::FILLED);
    }
    for (int n : {150, 20}) {
      detector.Detect(img, mask, n, &mine);
      cv::goodFeaturesToTrack(img, ref, n, 0.01, 30.0, mask, 3);
      ASSERT_EQ(mine.size(), ref.size()) << "seed " << seed << " n " << n;
      // Measured 1.0, and the top 5 within 0 px, for texture seeds 1-20.
      EXPECT_GE(Overlap(mine, ref), 0.97) << "seed " << seed << " n " << n;
      // The strongest corners agree one to one, in order.
      for (int i = 0; i < 5; ++i) {
        EXPECT_LT(std::hypot(mine[i].x - ref[i].x, mine[i].y - ref[i].y), 0.5) << "rank " << i;
      }
      for (const auto& p : mine) EXPECT_NE(mask.at<unsigned char>(cvRound(p.y), cvRound(p.x)), 0);
      for (std::size_t i = 0; i < mine.size(); ++i)
        for (std::size_t j = i + 1; j < mine.size(); ++j)
          ASSERT_GE(std::hypot(mine[i].x - mine[j].x, mine[i].y - mine[j].y), 30.0);
    }
  }
}

TEST(ShiTomasiDetector, FlatImageOrFullMaskGivesNothing) {
  ShiTomasiDetector detector(ShiTomasiOptions{});
  std::vector<cv::Point2f> out;
  detector.Detect(cv::Mat(100, 100, CV_8UC1, cv::Scalar(7)), cv::Mat(), 50, &out);
  EXPECT_TRUE(out.empty());
  detector.Detect(Texture(cv::Size(100, 100), 3), cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), 50, &out);
  EXPECT_TRUE(out.empty());
}

// Grey 128 plus Gaussian read noise of sigma grey levels: a blank wall.
cv::Mat Noise(cv::Size size, double sigma, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat f(size, CV_32FC1), out;
  rng.fill(f, cv::RNG::NORMAL, 128.0, sigma);
  f.convertTo(out, CV_8UC1);
  return out;
}

TEST(ShiTomasiDetector, AbsoluteFloorRejectsPureNoiseButKeepsTexture) {
  // The tracker's default floor (KltTrackerOptions::corner_min_eigenvalue).
  const double floor = 4.0;
  ShiTomasiDetector relative(ShiTomasiOptions{0.01, 30.0, 3, 0.0});
  ShiTomasiDetector floored(ShiTomasiOptions{0.01, 30.0, 3, floor});
  std::vector<cv::Point2f> rel, abs;
  std::size_t noise_corners = 0;
  for (int seed = 1; seed <= 3; ++seed) {
    // Noise of sigma 2 grey levels (the simulator's default, and typical of a global-shutter
    // camera): the relative threshold fills the image with "corners", the floor (almost) none.
    const cv::Mat noise = Noise(cv::Size(752, 480), 2.0, seed);
    relative.Detect(noise, cv::Mat(), 150, &rel);
    floored.Detect(noise, cv::Mat(), 150, &abs);
    EXPECT_EQ(rel.size(), 150u) << "seed " << seed;
    noise_corners += abs.size();

    // The same noise on a texture: the floor keeps (nearly) the same corners.
    cv::Mat textured;
    cv::addWeighted(Texture(cv::Size(752, 480), seed), 1.0, noise, 1.0, -128.0, textured);
    relative.Detect(textured, cv::Mat(), 150, &rel);
    floored.Detect(textured, cv::Mat(), 150, &abs);
    EXPECT_GE(rel.size(), 100u);
    // Measured 150 of 150 and overlap 1.0 for noise seeds 1-200.
    EXPECT_GE(abs.size(), 0.95 * rel.size()) << "seed " << seed;
    EXPECT_GE(Overlap(abs, rel), 0.9) << "seed " << seed;
  }
  // The floor sits in the far tail of the noise's min-eigenvalue over 361k pixels: seeds 1-3 give
  // none, but 16 of noise seeds 1-200 gave 1 (one gave 2), 0.085 per image. "None in each of 3"
  // failed for 8% of seeds per image; the sum over the 3 (Poisson, mean 0.26) exceeds 3 with
  // p = 2e-4, against the 450 the relative threshold takes.
  EXPECT_LE(noise_corners, 3u);
}

TEST(ShiTomasiDetector, FloorIsInGreyLevelsPerPixelOfTheFloorImage) {
  // A bright square on black: its corners have a strong response; lowering the contrast by 16x
  // lowers the eigenvalue by 256x, and the floor, in grey levels, sees that.
  cv::Mat strong(100, 100, CV_8UC1, cv::Scalar(0));
  strong(cv::Rect(30, 30, 40, 40)).setTo(160);
  const cv::Mat weak = strong / 16;  // 10 grey levels of contrast
  std::vector<cv::Point2f> out;
  ShiTomasiDetector low(ShiTomasiOptions{0.01, 10.0, 3, 1.0});
  ShiTomasiDetector high(ShiTomasiOptions{0.01, 10.0, 3, 1000.0});
  low.Detect(weak, cv::Mat(), 10, &out);
  EXPECT_EQ(out.size(), 4u);
  high.Detect(weak, cv::Mat(), 10, &out);
  EXPECT_EQ(out.size(), 0u);
  high.Detect(strong, cv::Mat(), 10, &out);
  EXPECT_EQ(out.size(), 4u);
  // Ranked on one image, floored on another: the weak image's corners pass a floor measured on
  // the strong one, and not the other way round.
  high.Detect(weak, strong, cv::Mat(), 10, &out);
  EXPECT_EQ(out.size(), 4u);
  high.Detect(strong, weak, cv::Mat(), 10, &out);
  EXPECT_EQ(out.size(), 0u);
}

TEST(ShiTomasiDetector, FloorOnAnotherImageIsTheFullResponseAtThePoint) {
  // Detect(image, floor_image, ...) evaluates the floor image's response only at the candidates
  // it is about to take (with a fast path away from the border); with floor_image == image it
  // must give exactly what the one-image Detect gives from the full response image, near the
  // border and inside, for every block size, with and without min distance.
  for (int block : {3, 5}) {
    for (double min_d : {0.0, 7.0}) {
      for (int seed = 1; seed <= 3; ++seed) {
        cv::Mat image;
        // Weak texture plus noise: the floor takes some candidates and rejects others.
        cv::addWeighted(Texture(cv::Size(160, 120), seed), 0.08, Noise(cv::Size(160, 120), 2.0, seed), 1.0,
                        -10.0, image);
        cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(255));
        mask(cv::Rect(40, 30, 30, 20)).setTo(0);
        ShiTomasiDetector d(ShiTomasiOptions{0.01, min_d, block, 2.0});
        ShiTomasiDetector no_floor(ShiTomasiOptions{0.01, min_d, block, 0.0});
        std::vector<cv::Point2f> one, two, all;
        for (const cv::Mat& m : {cv::Mat(), mask}) {
          d.Detect(image, m, 5000, &one);
          d.Detect(image, image, m, 5000, &two);
          no_floor.Detect(image, m, 5000, &all);
          EXPECT_GT(all.size(), one.size() + 10) << "the floor should reject some candidates";
          ASSERT_GT(one.size(), 10u) << "block " << block << " seed " << seed;
          ASSERT_EQ(one.size(), two.size()) << "block " << block << " min_d " << min_d << " seed " << seed;
          for (std::size_t i = 0; i < one.size(); ++i) ASSERT_EQ(one[i], two[i]) << i;
        }
      }
    }
  }
}

TEST(ShiTomasiDetector, BadOptionsNameTheField) {
  auto expect_throw = [](ShiTomasiOptions o, const std::string& field) {
    try {
      ShiTomasiDetector d(o);
      ADD_FAILURE() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
    }
  };
  expect_throw(ShiTomasiOptions{0.01, 30.0, 4, 0.0}, "block_size");
  expect_throw(ShiTomasiOptions{0.0, 30.0, 3, 0.0}, "quality");
  expect_throw(ShiTomasiOptions{0.01, -1.0, 3, 0.0}, "min_distance_px");
  expect_throw(ShiTomasiOptions{0.01, 30.0, 3, -1.0}, "min_eigenvalue");
  expect_throw(ShiTomasiOptions{0.01, 30.0, 3, NAN}, "min_eigenvalue");
}

}  // namespace
}  // namespace mdevio
