// The KLT tracker on synthetic image pairs and sequences with known motion: sub-pixel accuracy
// against the known warp, persistent ids and growing track lengths, the min-distance rule with
// longer tracks winning, points leaving the image, RANSAC against an independently moving
// patch, IMU-rotation and pixel predictions, DIFT wiring, depth sampling, and bad input.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "mdevio/frontend/depth_sampling.h"
#include "mdevio/frontend/klt_tracker.h"

namespace mdevio {
namespace {

constexpr int kW = 752, kH = 480;
constexpr double kF = 460.0;
constexpr std::int64_t kDtNs = 50'000'000;  // 20 Hz

std::shared_ptr<const CameraModel> TestCamera() {
  CameraConfig c;
  c.model = "pinhole";  // no distortion: pixel-space warps are physical motions
  c.width = kW;
  c.height = kH;
  c.fx = c.fy = kF;
  c.cx = (kW - 1) / 2.0;
  c.cy = (kH - 1) / 2.0;
  return CreateCameraModel(c);
}

// Multi-scale smooth noise, 8 bit: corners everywhere, no repeating pattern.
cv::Mat MakeTexture(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(size, CV_32FC1, cv::Scalar(0));
  for (int scale : {1, 3, 9, 27}) {
    cv::Mat small(std::max(size.height / scale, 2), std::max(size.width / scale, 2), CV_32FC1);
    rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::Mat up;
    cv::resize(small, up, size, 0, 0, cv::INTER_CUBIC);
    acc += up * (scale == 1 ? 0.6 : 1.0);
  }
  cv::GaussianBlur(acc, acc, cv::Size(0, 0), 1.5);
  cv::Mat out;
  cv::normalize(acc, acc, 0, 255, cv::NORM_MINMAX);
  acc.convertTo(out, CV_8UC1);
  return out;
}

// image(u, v) = src(u + offset.x, v + offset.y), bilinear.
cv::Mat Crop(const cv::Mat& src, cv::Point2d offset, cv::Size size = cv::Size(kW, kH)) {
  const cv::Matx23d M(1, 0, offset.x, 0, 1, offset.y);
  cv::Mat out;
  cv::warpAffine(src, out, M, size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  return out;
}

cv::Point2d Apply(const cv::Matx33d& H, const Eigen::Vector2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

std::map<std::int64_t, TrackedFeature> ById(const FeatureFrame& f) {
  std::map<std::int64_t, TrackedFeature> m;
  for (const auto& x : f.features) m[x.id] = x;
  return m;
}

// Frame 1 = frame 0 warped by H (pixel p -> H p). Returns the errors |tracked - H p| in px.
std::vector<double> TrackPair(KltTracker* tracker, const cv::Mat& big, const cv::Matx33d& H,
                              std::size_t* n_first = nullptr) {
  const cv::Point2d o(100, 100);
  const cv::Mat img0 = Crop(big, o);
  const cv::Matx33d T(1, 0, -o.x, 0, 1, -o.y, 0, 0, 1);
  cv::Mat img1;
  cv::warpPerspective(big, img1, H * T, cv::Size(kW, kH), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const auto f0 = ById(tracker->TrackFrame(0, img0));
  const FeatureFrame& f1 = tracker->TrackFrame(kDtNs, img1);
  std::vector<double> err;
  for (const auto& f : f1.features) {
    if (f.track_length < 2) continue;
    const cv::Point2d expected = Apply(H, f0.at(f.id).pixel);
    err.push_back(std::hypot(f.pixel.x() - expected.x, f.pixel.y() - expected.y));
  }
  if (n_first) *n_first = f0.size();
  return err;
}

TEST(KltTracker, HomographyPairTrackedToSubPixel) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 1);
  const cv::Matx33d H(1.01, 0.006, 3.2, -0.004, 0.995, -1.7, 1.5e-5, -1.0e-5, 1.0);
  for (bool equalize : {true, false}) {
    KltTrackerOptions o;
    o.equalize = equalize;
    KltTracker tracker(o, TestCamera());
    std::size_t n0 = 0;
    const std::vector<double> err = TrackPair(&tracker, big, H, &n0);
    std::cout << "[measured] homography pair, CLAHE " << (equalize ? "on" : "off") << ": " << n0
              << " features, " << err.size() << " tracked, median error " << Median(err)
              << " px, 95th percentile " << Quantile(err, 0.95) << " px\n";
    // Measured (CLAHE on / off): 142 / 144 of 150 tracked, median 0.060 / 0.026 px, p95 0.30 /
    // 0.07 px. Texture seeds 0-20 (as offsets to all textures): worst 141, 0.063 px, 0.31 px.
    EXPECT_GE(n0, 140u);
    EXPECT_GE(err.size(), 0.9 * n0);
    EXPECT_LT(Median(err), 0.1);
    EXPECT_LT(Quantile(err, 0.95), 0.5);
  }
}

void ExpectMinDistance(const FeatureFrame& frame, double min_dist) {
  // The mask is drawn at rounded positions with a rasterized circle: allow 1.5 px.
  for (std::size_t i = 0; i < frame.features.size(); ++i)
    for (std::size_t j = i + 1; j < frame.features.size(); ++j)
      ASSERT_GE((frame.features[i].pixel - frame.features[j].pixel).norm(), min_dist - 1.5)
          << "features " << frame.features[i].id << " and " << frame.features[j].id;
}

TEST(KltTracker, SequenceKeepsIdsGrowsTracksAndRespectsMinDistance) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 2);
  const KltTrackerOptions o;
  KltTracker tracker(o, TestCamera());
  const cv::Point2d step(2.3, -1.1);  // content moves by -step per frame
  std::map<std::int64_t, TrackedFeature> prev;
  std::int64_t max_id_so_far = -1;
  std::vector<double> err, vel_err;
  int max_len = 0;
  for (int k = 0; k < 12; ++k) {
    const FeatureFrame& f = tracker.TrackFrame(k * kDtNs, Crop(big, cv::Point2d(50, 120) + k * step));
    EXPECT_EQ(f.t_ns, k * kDtNs);
    EXPECT_LE(f.features.size(), 150u);
    EXPECT_GE(f.features.size(), 120u);
    std::set<std::int64_t> ids;
    std::int64_t max_id = max_id_so_far;
    for (const TrackedFeature& x : f.features) {
      EXPECT_TRUE(ids.insert(x.id).second) << "duplicate id " << x.id;
      EXPECT_DOUBLE_EQ(x.normalized_point.z(), 1.0);
      EXPECT_NEAR(x.normalized_point.x(), (x.pixel.x() - (kW - 1) / 2.0) / kF, 1e-12);
      if (x.track_length == 1) {
        EXPECT_GT(x.id, max_id_so_far) << "new features get new ids";
        EXPECT_EQ(x.pixel_velocity.norm(), 0.0);
      } else {
        ASSERT_TRUE(prev.count(x.id)) << "id " << x.id << " continues a track of the previous frame";
        EXPECT_EQ(x.track_length, prev.at(x.id).track_length + 1);
        const Eigen::Vector2d expected = prev.at(x.id).pixel - Eigen::Vector2d(step.x, step.y);
        err.push_back((x.pixel - expected).norm());
        // Velocity of the content: -step per 50 ms.
        vel_err.push_back((x.pixel_velocity - Eigen::Vector2d(-step.x, -step.y) / 0.05).norm());
        EXPECT_NEAR((x.normalized_velocity * kF - x.pixel_velocity).norm(), 0.0, 1e-6);
      }
      max_id = std::max(max_id, x.id);
      max_len = std::max(max_len, x.track_length);
    }
    ExpectMinDistance(f, o.min_distance_px);
    max_id_so_far = max_id;
    prev = ById(f);
  }
  std::cout << "[measured] 12-frame translation: median error " << Median(err) << " px, median velocity error "
            << Median(vel_err) << " px/s, longest track " << max_len << "\n";
  // Measured: 150 features every frame, median 0.026 px, 0.52 px/s; texture seeds 0-20: 150,
  // worst 0.028 px, 0.56 px/s.
  EXPECT_EQ(max_len, 12);
  EXPECT_LT(Median(err), 0.1);
  EXPECT_LT(Median(vel_err), 2.0);  // 0.1 px / 50 ms
}

TEST(KltTracker, LongerTracksWinTheMinDistanceMask) {
  // Zoom out about the centre: features crowd together and some must give way.
  const cv::Mat big = MakeTexture(cv::Size(kW * 2, kH * 2), 3);
  const KltTrackerOptions o;
  KltTracker tracker(o, TestCamera());
  const cv::Point2d c((kW - 1) / 2.0, (kH - 1) / 2.0);
  double scale = 1.0;
  auto frame_at = [&](double s) {
    // image(p) = big(centre_big + (p - c) / s): scale s < 1 shows more of the scene.
    const cv::Point2d cb(kW, kH);
    const cv::Matx23d M(1 / s, 0, cb.x - c.x / s, 0, 1 / s, cb.y - c.y / s);
    cv::Mat out;
    cv::warpAffine(big, out, M, cv::Size(kW, kH), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
    return out;
  };
  std::map<std::int64_t, TrackedFeature> prev;
  int masked_away = 0, unexplained = 0, total = 0;
  for (int k = 0; k < 8; ++k) {
    const double next_scale = k < 3 ? 1.0 : scale * 0.93;
    const FeatureFrame& f = tracker.TrackFrame(k * kDtNs, frame_at(next_scale));
    ExpectMinDistance(f, o.min_distance_px);
    const auto now = ById(f);
    for (const auto& [id, p] : prev) {
      const Eigen::Vector2d pred = Eigen::Vector2d(c.x, c.y) + (next_scale / scale) * (p.pixel - Eigen::Vector2d(c.x, c.y));
      if (now.count(id) || pred.x() < 25 || pred.y() < 25 || pred.x() > kW - 26 || pred.y() > kH - 26) continue;
      ++total;
      // Dropped: there must be a track at least as long, near where this one went.
      bool explained = false;
      for (const auto& [id2, q] : now) {
        if (q.track_length >= 2 && q.track_length - 1 >= p.track_length &&
            (q.pixel - pred).norm() <= o.min_distance_px + 1.5) {
          explained = true;
        }
      }
      masked_away += explained;
      unexplained += !explained;
    }
    prev = now;
    scale = next_scale;
  }
  std::cout << "[measured] zoom-out: " << masked_away << " tracks gave way to longer ones, "
            << unexplained << " other drops\n";
  // Measured 102 and 0; texture seeds 0-20: 82-107 and at most 3.
  EXPECT_GE(masked_away, 10);
  EXPECT_LE(unexplained, std::max(2, masked_away / 10));
}

TEST(KltTracker, PointsLeavingTheImageAreDropped) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 4);
  KltTracker tracker(KltTrackerOptions{}, TestCamera());
  const double shift = 35.0;  // content moves 35 px to the left
  const auto f0 = ById(tracker.TrackFrame(0, Crop(big, {60, 60})));
  const FeatureFrame& f1 = tracker.TrackFrame(kDtNs, Crop(big, {60 + shift, 60}));
  int leaving = 0, leaving_kept = 0;
  for (const auto& [id, p] : f0) {
    if (p.pixel.x() < shift - 0.5) ++leaving;
  }
  std::vector<double> err;
  for (const TrackedFeature& x : f1.features) {
    EXPECT_TRUE(tracker.camera().IsInImage(x.pixel, 1.0));
    if (x.track_length < 2) continue;
    const Eigen::Vector2d p0 = f0.at(x.id).pixel;
    if (p0.x() < shift - 0.5) ++leaving_kept;
    err.push_back((x.pixel - (p0 - Eigen::Vector2d(shift, 0))).norm());
  }
  EXPECT_GE(leaving, 3) << "the test needs features in the strip that leaves";
  EXPECT_EQ(leaving_kept, 0);
  // CLAHE (on by default) remaps each tile by its histogram, which a 35 px jump changes: 0.11 px
  // measured here against 0.03 px without it. Texture seeds 0-20: 5-11 leaving, worst 0.136 px.
  EXPECT_LT(Median(err), 0.2);
}

TEST(KltTracker, RansacRejectsAnIndependentlyMovingPatch) {
  // Background moves 3 px right and a large near patch A 7 px right: one camera translation
  // along x explains both. Patch B turns 8 degrees about its centre (an object moving on its
  // own): its displacements point every way, so no epipolar geometry holds them with the rest.
  // (A patch merely translating differently would not do: with a planar background, some
  // epipole always explains a second translating group, and RANSAC rightly keeps it.)
  // Near the vertical through B's centre the turn is horizontal, along the (horizontal)
  // epipolar lines, where no fundamental matrix can see it (RANSAC kept 103 of 330 such tracks
  // over 41 texture sets): B's count is of the tracks that leave their epipolar line by > 3 px
  // (3x the RANSAC threshold). RANSAC keeps 1.5% of those, in clusters (0-3 of 19-31 per set),
  // so the count is summed over 4 texture sets. Before (one set, all of B, <= 10%), 7 of 20
  // texture seeds failed: B was kept 8.4% of the time on average.
  const cv::Matx23d b_turn = cv::getRotationMatrix2D(cv::Point2f(149.5f, 149.5f), 8.0, 1.0);
  const cv::Rect ra(40, 200, 320, 240), rb(480, 30, 200, 200);
  const cv::Rect ra1 = ra + cv::Point(7, 0);
  auto inside = [](const cv::Rect& r, const Eigen::Vector2d& p, int margin) {
    return p.x() >= r.x + margin && p.y() >= r.y + margin && p.x() < r.x + r.width - margin &&
           p.y() < r.y + r.height - margin;
  };
  struct Counts {
    int b_total = 0, b_kept = 0, b_on_line = 0, b_on_line_kept = 0, a_total = 0, a_kept = 0, bg_total = 0,
        bg_kept = 0;
  };
  int b_total = 0, b_kept = 0;
  for (std::uint64_t set = 0; set < 4; ++set) {
    SCOPED_TRACE("texture set " + std::to_string(set));
    const cv::Mat bg = MakeTexture(cv::Size(kW + 100, kH + 100), 5 + 10 * set);
    const cv::Mat ta = MakeTexture(cv::Size(320, 240), 6 + 10 * set);
    const cv::Mat tb = MakeTexture(cv::Size(300, 300), 7 + 10 * set);
    auto frame = [&](double bg_dx, int a_dx, double b_deg) {
      cv::Mat img = Crop(bg, {50 - bg_dx, 50});
      ta.copyTo(img(ra + cv::Point(a_dx, 0)));
      cv::Mat rot;
      cv::warpAffine(tb, rot, cv::getRotationMatrix2D(cv::Point2f(149.5f, 149.5f), b_deg, 1.0), tb.size(),
                     cv::INTER_LINEAR, cv::BORDER_REFLECT);
      rot(cv::Rect(50, 50, 200, 200)).copyTo(img(rb));
      return img;
    };
    auto run = [&](bool ransac) {
      KltTrackerOptions o;
      o.fundamental_ransac = ransac;
      o.max_features = 400;  // dense enough for a real count on B
      o.min_distance_px = 20.0;
      KltTracker tracker(o, TestCamera());
      const auto f0 = ById(tracker.TrackFrame(0, frame(0, 0, 0.0)));
      const auto f1 = ById(tracker.TrackFrame(kDtNs, frame(3, 7, 8.0)));
      Counts c;
      for (const auto& [id, p] : f0) {
        const bool kept = f1.count(id) && f1.at(id).track_length == 2;
        if (inside(rb, p.pixel, 15)) {
          // Distance moved off the epipolar line: the vertical part of B's turn.
          const cv::Vec2d q(p.pixel.x() - rb.x + 50, p.pixel.y() - rb.y + 50);
          const double off_line = std::abs(b_turn(1, 0) * q[0] + b_turn(1, 1) * q[1] + b_turn(1, 2) - q[1]);
          const bool on_line = off_line <= 3.0;
          c.b_on_line += on_line;
          c.b_on_line_kept += on_line && kept;
          c.b_total += !on_line;
          c.b_kept += !on_line && kept;
        } else if (inside(ra, p.pixel, 12) && inside(ra1, p.pixel + Eigen::Vector2d(7, 0), 12)) {
          ++c.a_total;
          c.a_kept += kept;
        } else if (!inside(ra1 | ra, p.pixel, -12) && !inside(rb, p.pixel, -12) && p.pixel.x() < kW - 20) {
          ++c.bg_total;
          c.bg_kept += kept;
        }
      }
      std::cout << "[measured] moving patch, set " << set << ", RANSAC " << (ransac ? "on" : "off") << ": kept "
                << c.b_kept << "/" << c.b_total << " on the turning patch B (and " << c.b_on_line_kept << "/"
                << c.b_on_line << " moving along their epipolar line), " << c.a_kept << "/" << c.a_total
                << " on A, " << c.bg_kept << "/" << c.bg_total << " on the background\n";
      return c;
    };
    const Counts on = run(true), off = run(false);
    b_total += on.b_total;
    b_kept += on.b_kept;
    // Measured (sets 0-3): A >= 0.95, background >= 0.86, B without RANSAC >= 0.85; worst
    // of 124 texture sets: 0.87, 0.86, 0.68.
    EXPECT_GE(on.a_kept, 0.8 * on.a_total);
    EXPECT_GE(on.bg_kept, 0.8 * on.bg_total);
    // Without RANSAC most of B's tracks survive: the rejection below is RANSAC's doing.
    EXPECT_GE(off.b_kept, off.b_total / 2);
  }
  // Measured 0 of 88 kept; 31 runs of 4 other texture sets: 0-6 kept (at most 5.9%) of 85-109.
  EXPECT_GE(b_total, 60);
  EXPECT_LE(b_kept, b_total / 10);
}

TEST(KltTracker, RotationAndPixelPredictionsStartLkAtTheRightPlace) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 8);
  // Pure rotation: p_prev = R_prev_cur p_cur, so pixels move by K R_prev_cur^T K^-1.
  const Eigen::Matrix3d R_prev_cur =
      (Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitX())).toRotationMatrix();
  Eigen::Matrix3d K;
  K << kF, 0, (kW - 1) / 2.0, 0, kF, (kH - 1) / 2.0, 0, 0, 1;
  const Eigen::Matrix3d He = K * R_prev_cur.transpose() * K.inverse();
  cv::Matx33d H;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) H(r, c) = He(r, c);
  const cv::Point2d o(100, 100);
  const cv::Mat img0 = Crop(big, o);
  cv::Mat img1;
  cv::warpPerspective(big, img1, H * cv::Matx33d(1, 0, -o.x, 0, 1, -o.y, 0, 0, 1), cv::Size(kW, kH),
                      cv::INTER_LINEAR, cv::BORDER_REFLECT);

  KltTrackerOptions opt;
  opt.lk_max_level = 0;  // no pyramid: a ~33 px jump is out of LK's reach without a prediction
  opt.equalize = false;  // CLAHE tiles see different content after a 33 px jump (0.17 px median)
  auto count_good = [&](int mode, double* median) {
    KltTracker tracker(opt, TestCamera());
    const FeatureFrame f0copy = tracker.TrackFrame(0, img0);
    const auto f0 = ById(f0copy);
    std::vector<cv::Point2f> pred;
    for (const auto& x : f0copy.features) {
      const cv::Point2d q = Apply(H, x.pixel);
      pred.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    }
    const FeatureFrame& f1 = mode == 0   ? tracker.TrackFrame(kDtNs, img1)
                             : mode == 1 ? tracker.TrackFrame(kDtNs, img1, R_prev_cur)
                                         : tracker.TrackFrame(kDtNs, img1, pred);
    std::vector<double> err;
    int good = 0;
    for (const auto& x : f1.features) {
      if (x.track_length < 2) continue;
      const cv::Point2d e = Apply(H, f0.at(x.id).pixel);
      err.push_back(std::hypot(x.pixel.x() - e.x, x.pixel.y() - e.y));
      good += err.back() < 0.5;
    }
    *median = Median(err);
    return good;
  };
  double med_none = 0, med_rot = 0, med_px = 0;
  const int good_none = count_good(0, &med_none);
  const int good_rot = count_good(1, &med_rot);
  const int good_px = count_good(2, &med_px);
  std::cout << "[measured] 4 deg rotation, no pyramid: correctly tracked without prediction "
            << good_none << ", with rotation prediction " << good_rot << " (median " << med_rot
            << " px), with pixel prediction " << good_px << " (median " << med_px << " px)\n";
  // Measured 0 / 128 / 128 tracked, median 0.078 px with either prediction. Texture seeds 0-20:
  // at most 1 without, >= 122 with, median 0.066-0.085 px (mean 0.077, sd 0.005: 0.1 is 4.6 sd).
  EXPECT_GE(good_rot, 100);
  EXPECT_LT(med_rot, 0.1);
  EXPECT_GE(good_px, 100);
  EXPECT_LT(med_px, 0.1);
  EXPECT_LT(good_none, good_rot / 2);
}

TEST(KltTracker, DiftComposesTheTrackingImageAndFindsCornersOnFlatTexture) {
  // A flat camera image (no texture at all) with a textured depth map.
  const cv::Mat depth_tex = MakeTexture(cv::Size(kW + 200, kH + 200), 9);
  auto depth_at = [&](cv::Point2d offset) {
    cv::Mat d8 = Crop(depth_tex, offset), d;
    d8.convertTo(d, CV_32FC1, 1.0 / 255.0, 0.2);  // inverse depth 0.2 .. 1.2
    return d;
  };
  const cv::Mat flat(kH, kW, CV_8UC1, cv::Scalar(120));

  KltTrackerOptions o;
  KltTracker plain(o, TestCamera());
  EXPECT_EQ(plain.TrackFrame(0, flat, depth_at({50, 50})).features.size(), 0u);

  o.dift.enabled = true;
  o.equalize = false;
  // The injected depth carries 0.114 of the grey scale, so this smooth texture's corners lie
  // below the default noise floor (which is meant for camera noise; a noise-free flat image has
  // none): this test is about the composition's wiring, so the floor is off.
  o.corner_min_eigenvalue = 0.0;
  KltTracker dift(o, TestCamera());
  const cv::Mat d0 = depth_at({50, 50});
  const auto f0 = ById(dift.TrackFrame(0, flat, d0));
  DiftComposer composer(o.dift);
  cv::Mat expected;
  composer.Compose(flat, d0, DepthKind::kInverse, &expected);
  EXPECT_EQ(cv::countNonZero(dift.tracking_image() != expected), 0);
  EXPECT_GE(f0.size(), 100u);
  const FeatureFrame& f1 = dift.TrackFrame(kDtNs, flat, depth_at({52, 49}));
  std::vector<double> err;
  for (const auto& x : f1.features) {
    if (x.track_length == 2) err.push_back((x.pixel - (f0.at(x.id).pixel - Eigen::Vector2d(2, -1))).norm());
  }
  std::cout << "[measured] flat image + textured depth, DIFT: " << f0.size() << " features, "
            << err.size() << " tracked, median error " << Median(err) << " px\n";
  // Measured 148 of 150, median 0.0012 px; texture seeds 0-20: >= 145, worst 0.025 px.
  EXPECT_GE(err.size(), 0.8 * f0.size());
  EXPECT_LT(Median(err), 0.1);
}

// Near squares (inverse depth 1) on a far background (0.25): every square's rim is an occlusion
// edge, and its corners are strong corners of the DIFT composition.
cv::Mat SquaresDepth() {
  cv::Mat d(kH, kW, CV_32FC1, cv::Scalar(0.25f));
  for (int y = 40; y + 40 <= kH; y += 100)
    for (int x = 40; x + 40 <= kW; x += 100) d(cv::Rect(x, y, 40, 40)).setTo(1.0f);
  return d;
}

// Features of `f` whose 7x7 neighbourhood in `depth` holds both depths (on a rim, as the
// occlusion mask with radius 3 sees it).
int OnRims(const FeatureFrame& f, const cv::Mat& depth) {
  int n = 0;
  for (const TrackedFeature& x : f.features) {
    const int u = static_cast<int>(std::lround(x.pixel.x()));
    const int v = static_cast<int>(std::lround(x.pixel.y()));
    double lo = 0, hi = 0;
    const cv::Rect win = cv::Rect(u - 3, v - 3, 7, 7) & cv::Rect(0, 0, depth.cols, depth.rows);
    cv::minMaxLoc(depth(win), &lo, &hi);
    n += hi > lo ? 1 : 0;
  }
  return n;
}

TEST(KltTracker, NewCornersAvoidOcclusionEdgesUnlessNothingElseIsLeft) {
  const cv::Mat depth = SquaresDepth();
  KltTrackerOptions o;
  o.dift.enabled = true;
  KltTrackerOptions masked = o;
  masked.occlusion_edges.ratio = 0.2;  // a jump of 4x: edges within 3 px of every rim
  // Textured image: plenty of corners away from the rims.
  const cv::Mat tex = Crop(MakeTexture(cv::Size(kW + 200, kH + 200), 4), {30, 30});
  KltTracker plain_t(o, TestCamera()), masked_t(masked, TestCamera());
  const FeatureFrame a = plain_t.TrackFrame(0, tex, depth);
  const FeatureFrame b = masked_t.TrackFrame(0, tex, depth);
  const int rims_plain = OnRims(a, depth), rims_masked = OnRims(b, depth);
  std::cout << "[measured] textured image, DIFT on square depth edges: " << a.features.size()
            << " features, " << rims_plain << " on rims; with the occlusion mask "
            << b.features.size() << ", " << rims_masked << " on rims\n";
  // Measured: 93 of 150 on rims without the mask (the composition's depth corners win even on
  // texture), 0 of 150 with it.
  EXPECT_GE(rims_plain, 30);
  EXPECT_EQ(rims_masked, 0);
  EXPECT_EQ(b.features.size(), a.features.size());  // found elsewhere instead

  // Flat image: the rims' corners are all there is, so the mask falls back to them.
  o.equalize = masked.equalize = false;
  o.corner_min_eigenvalue = masked.corner_min_eigenvalue = 0.0;  // see the DIFT wiring test
  const cv::Mat flat(kH, kW, CV_8UC1, cv::Scalar(120));
  KltTracker plain_f(o, TestCamera()), masked_f(masked, TestCamera());
  const FeatureFrame c = plain_f.TrackFrame(0, flat, depth);
  const FeatureFrame d = masked_f.TrackFrame(0, flat, depth);
  std::cout << "[measured] flat image: " << c.features.size() << " features without the mask, "
            << d.features.size() << " with it\n";
  ASSERT_GE(c.features.size(), 20u);
  EXPECT_EQ(d.features.size(), c.features.size());
  EXPECT_EQ(OnRims(d, depth), static_cast<int>(d.features.size()));

  // No map, no mask: the option changes nothing without depth.
  KltTracker plain_n(o, TestCamera()), masked_n(masked, TestCamera());
  const FeatureFrame e = plain_n.TrackFrame(0, tex, cv::Mat());
  const FeatureFrame g = masked_n.TrackFrame(0, tex, cv::Mat());
  ASSERT_EQ(e.features.size(), g.features.size());
  for (std::size_t i = 0; i < e.features.size(); ++i)
    EXPECT_EQ(e.features[i].pixel, g.features[i].pixel);
}

TEST(KltTracker, DepthValuesAreSampledAndNaNRegionsGiveNaN) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 10);
  // Inverse depth map at half resolution; its left half is NaN.
  cv::Mat depth(kH / 2, kW / 2, CV_32FC1);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u)
      depth.at<float>(v, u) = u < depth.cols / 2 ? NAN : 1.0f + 0.001f * u + 0.01f * v;
  KltTrackerOptions o;
  KltTracker tracker(o, TestCamera());
  const FeatureFrame& f = tracker.TrackFrame(0, Crop(big, {70, 70}), depth);
  ASSERT_TRUE(f.has_depth);
  int n_nan = 0, n_val = 0;
  for (const auto& x : f.features) {
    const float expected = SampleDepth(depth, DepthKind::kInverse, DepthSampling::kMaxInverse5x5, x.pixel, {kW, kH});
    if (x.pixel.x() < kW / 2.0 - 8) {
      EXPECT_TRUE(std::isnan(x.depth_value));
      ++n_nan;
    } else if (x.pixel.x() > kW / 2.0 + 8) {
      // Nearest valid pixel of the 5x5 patch: the one at +2, +2 in map coordinates.
      const int cu = static_cast<int>(std::lround((x.pixel.x() + 0.5) / 2 - 0.5));
      const int cv_ = static_cast<int>(std::lround((x.pixel.y() + 0.5) / 2 - 0.5));
      const float by_hand = depth.at<float>(std::min(cv_ + 2, depth.rows - 1), std::min(cu + 2, depth.cols - 1));
      EXPECT_EQ(x.depth_value, by_hand);
      ++n_val;
    }
    if (!std::isnan(expected)) {
      EXPECT_EQ(x.depth_value, expected);
    }
  }
  EXPECT_GT(n_nan, 20);  // measured 74 and 73; texture seeds 0-20: >= 63
  EXPECT_GT(n_val, 20);
  const FeatureFrame& g = tracker.TrackFrame(kDtNs, Crop(big, {71, 70}));
  EXPECT_FALSE(g.has_depth);
  for (const auto& x : g.features) EXPECT_TRUE(std::isnan(x.depth_value));
}

template <typename F>
void ExpectInvalid(F f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument mentioning " << needle;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(KltTracker, BadInputThrowsClearErrorsAndLeavesStateIntact) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 11);
  KltTracker tracker(KltTrackerOptions{}, TestCamera());
  ExpectInvalid([&] { tracker.TrackFrame(0, cv::Mat()); }, "empty");
  ExpectInvalid([&] { tracker.TrackFrame(0, cv::Mat(kH, kW, CV_16UC1, cv::Scalar(3))); }, "CV_16UC1");
  ExpectInvalid([&] { tracker.TrackFrame(0, cv::Mat(kH, kW, CV_8UC4, cv::Scalar(3))); }, "CV_8UC4");
  ExpectInvalid([&] { tracker.TrackFrame(0, Crop(big, {0, 0}, cv::Size(640, 480))); }, "camera model is 752x480");
  const std::size_t n0 = tracker.TrackFrame(0, Crop(big, {10, 10})).features.size();
  ASSERT_GT(n0, 100u);
  ExpectInvalid([&] { tracker.TrackFrame(kDtNs, Crop(big, {11, 10}, cv::Size(640, 480))); },
                "changed mid-sequence from 752x480 to 640x480");
  ExpectInvalid([&] { tracker.TrackFrame(0, Crop(big, {11, 10})); }, "timestamp not after");
  ExpectInvalid([&] { tracker.TrackFrame(kDtNs, Crop(big, {11, 10}), cv::Mat(kH, kW, CV_64FC1)); },
                "CV_32FC1");
  ExpectInvalid([&] { tracker.TrackFrame(kDtNs, Crop(big, {11, 10}), cv::Mat(kH, kH, CV_32FC1)); },
                "aspect");
  ExpectInvalid([&] { tracker.TrackFrame(kDtNs, Crop(big, {11, 10}), std::vector<cv::Point2f>(3)); },
                "predicted_px has 3 entries");
  // None of that disturbed the tracks: the next good frame continues them.
  const FeatureFrame& f = tracker.TrackFrame(kDtNs, Crop(big, {11, 10}));
  int continued = 0;
  for (const auto& x : f.features) continued += x.track_length == 2;
  EXPECT_GE(continued, 0.9 * n0);  // measured 149 of 150; texture seeds 0-20: >= 147
  // A depth map full of NaN is not an error.
  EXPECT_NO_THROW(tracker.TrackFrame(2 * kDtNs, Crop(big, {12, 10}), cv::Mat(kH, kW, CV_32FC1, cv::Scalar(NAN))));
  KltTrackerOptions dift_opt;
  dift_opt.dift.enabled = true;
  KltTracker dift(dift_opt, TestCamera());
  EXPECT_NO_THROW(dift.TrackFrame(0, Crop(big, {12, 10}), cv::Mat(kH, kW, CV_32FC1, cv::Scalar(NAN))));

  KltTrackerOptions bad;
  bad.lk_window_px = 20;
  ExpectInvalid([&] { KltTracker t(bad, TestCamera()); }, "'lk_window_px'");
  bad = KltTrackerOptions{};
  bad.max_features = 0;
  ExpectInvalid([&] { KltTracker t(bad, TestCamera()); }, "'max_features'");
  bad = KltTrackerOptions{};
  bad.corner_min_eigenvalue = -1;
  ExpectInvalid([&] { KltTracker t(bad, TestCamera()); }, "'corner_min_eigenvalue'");
  bad.corner_min_eigenvalue = NAN;
  ExpectInvalid([&] { KltTracker t(bad, TestCamera()); }, "'corner_min_eigenvalue'");
  bad = KltTrackerOptions{};
  bad.ransac.threshold_px = -1;
  ExpectInvalid([&] { KltTracker t(bad, TestCamera()); }, "'threshold_px'");
  ExpectInvalid([&] { KltTracker t(KltTrackerOptions{}, nullptr); }, "camera is null");
}

TEST(KltTracker, CornerFloorKeepsClaheFromTurningNoiseIntoFeatures) {
  // A blank wall with read noise (sigma 2 grey levels) and one textured poster. CLAHE stretches
  // the wall's noise to full contrast, and the relative quality level alone then takes it for
  // corners; the floor, measured on the unequalized image, does not.
  cv::Mat wall(kH, kW, CV_8UC1);
  cv::RNG rng(5);
  cv::Mat f(kH, kW, CV_32FC1);
  rng.fill(f, cv::RNG::NORMAL, 128.0, 2.0);
  f.convertTo(wall, CV_8UC1);
  const cv::Rect poster(300, 180, 150, 120);
  cv::Mat patch = MakeTexture(poster.size(), 13) / 2 + 64;
  patch.copyTo(wall(poster));

  KltTrackerOptions vins;
  vins.corner_min_eigenvalue = 0.0;
  KltTracker no_floor(vins, TestCamera());
  KltTracker with_floor(KltTrackerOptions{}, TestCamera());
  ASSERT_GT(KltTrackerOptions{}.corner_min_eigenvalue, 0.0);
  auto off_poster = [&](const FeatureFrame& fr) {
    int n = 0;
    for (const auto& x : fr.features) {
      n += !poster.contains(cv::Point(cvRound(x.pixel.x()), cvRound(x.pixel.y())));
    }
    return n;
  };
  const FeatureFrame& a = no_floor.TrackFrame(0, wall);
  const int a_total = static_cast<int>(a.features.size()), a_off = off_poster(a);
  const FeatureFrame& b = with_floor.TrackFrame(0, wall);
  const int b_total = static_cast<int>(b.features.size()), b_off = off_poster(b);
  std::cout << "[measured] noisy wall + poster, CLAHE on: " << a_total << " features (" << a_off
            << " on the bare wall) without the floor, " << b_total << " (" << b_off << ") with it\n";
  // Measured 133, 0, 17; noise and texture seeds 0-20: >= 129, 0, >= 16.
  EXPECT_GT(a_off, 50);
  EXPECT_EQ(b_off, 0);
  EXPECT_GE(b_total, 8);  // the poster still gives its corners (about 4 x 5 cells of 30 px)
}

TEST(KltTracker, ColourInputAndBackwardCheck) {
  const cv::Mat big = MakeTexture(cv::Size(kW + 200, kH + 200), 12);
  KltTrackerOptions o;
  o.backward_check = true;
  KltTracker tracker(o, TestCamera());
  cv::Mat c0, c1;
  cv::cvtColor(Crop(big, {40, 40}), c0, cv::COLOR_GRAY2BGR);
  cv::cvtColor(Crop(big, {41.5, 40.5}), c1, cv::COLOR_GRAY2BGR);
  const auto f0 = ById(tracker.TrackFrame(0, c0));
  const FeatureFrame& f1 = tracker.TrackFrame(kDtNs, c1);
  std::vector<double> err;
  for (const auto& x : f1.features)
    if (x.track_length == 2) err.push_back((x.pixel - (f0.at(x.id).pixel - Eigen::Vector2d(1.5, 0.5))).norm());
  // Measured 0.967 tracked, median 0.017 px; texture seeds 0-20: >= 0.96, worst 0.021 px.
  EXPECT_GE(err.size(), 0.9 * f0.size());
  EXPECT_LT(Median(err), 0.1);
}

}  // namespace
}  // namespace mdevio
