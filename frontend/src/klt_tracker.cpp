#include "mdevio/frontend/klt_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "mdevio/frontend/depth_sampling.h"
#include "mdevio/frontend/fundamental_rejection.h"
#include "mdevio/frontend/shi_tomasi_detector.h"

namespace mdevio {

struct KltTracker::State {
  explicit State(const KltTrackerOptions& o)
      : dift(o.dift),
        edges(o.occlusion_edges),
        detector(ShiTomasiOptions{o.corner_quality, o.min_distance_px, o.corner_block_size,
                                  o.corner_min_eigenvalue}) {}

  DiftComposer dift;
  OcclusionEdgeMasker edges;
  ShiTomasiDetector detector;
  cv::Ptr<cv::CLAHE> clahe;

  bool has_prev = false;
  std::int64_t prev_t_ns = 0;
  cv::Size prev_size;

  // Tracking-image buffers and the two pyramids (previous and current), swapped every frame.
  cv::Mat grey, composed, tracking;
  std::vector<cv::Mat> prev_pyr, cur_pyr;
  int prev_pyr_level = 0;

  // One entry per live track, parallel arrays in one order (also the output order). prev_* are
  // the positions in the previous frame.
  std::vector<std::int64_t> ids;
  std::vector<int> lengths;
  std::vector<cv::Point2f> prev_px;
  std::vector<cv::Point2d> prev_xy;

  // Per-frame scratch, reused.
  std::vector<cv::Point2f> cur_px, back_px, new_px, edge_px, ransac_a, ransac_b;
  std::vector<cv::Point2d> cur_xy;
  std::vector<unsigned char> status, back_status, keep;
  std::vector<float> lk_error;
  std::vector<std::size_t> order;
  cv::Mat mask, edge_mask;

  FeatureFrame out;
  KltStageTimes times;
  std::int64_t next_id = 0;

  // Keeps the entries i with keep[i] != 0 of every per-track array (stable).
  void Compact(bool with_cur) {
    std::size_t w = 0;
    for (std::size_t r = 0; r < ids.size(); ++r) {
      if (!keep[r]) continue;
      ids[w] = ids[r];
      lengths[w] = lengths[r];
      prev_px[w] = prev_px[r];
      prev_xy[w] = prev_xy[r];
      if (with_cur) {
        cur_px[w] = cur_px[r];
        if (r < cur_xy.size()) cur_xy[w] = cur_xy[r];
      }
      ++w;
    }
    ids.resize(w);
    lengths.resize(w);
    prev_px.resize(w);
    prev_xy.resize(w);
    if (with_cur) {
      cur_px.resize(w);
      if (cur_xy.size() > w) cur_xy.resize(w);
    }
  }
};

KltTracker::KltTracker(const KltTrackerOptions& options, std::shared_ptr<const CameraModel> camera)
    : options_((options.Validate(), options)), camera_(std::move(camera)) {
  if (!camera_) throw std::invalid_argument("KltTracker: camera is null");
  state_ = std::make_unique<State>(options_);
  state_->clahe = cv::createCLAHE(options_.clahe_clip_limit,
                                  cv::Size(options_.clahe_tile_grid, options_.clahe_tile_grid));
  const std::size_t cap = 2 * static_cast<std::size_t>(options_.max_features);
  for (auto* v : {&state_->prev_px, &state_->cur_px, &state_->back_px, &state_->new_px,
                  &state_->ransac_a, &state_->ransac_b}) {
    v->reserve(cap);
  }
  state_->prev_xy.reserve(cap);
  state_->cur_xy.reserve(cap);
  state_->ids.reserve(cap);
  state_->lengths.reserve(cap);
  state_->status.reserve(cap);
  state_->back_status.reserve(cap);
  state_->keep.reserve(cap);
  state_->lk_error.reserve(cap);
  state_->order.reserve(cap);
  state_->out.features.reserve(cap);
}

KltTracker::~KltTracker() = default;

void KltTracker::Reset() {
  State& s = *state_;
  s.has_prev = false;
  s.ids.clear();
  s.lengths.clear();
  s.prev_px.clear();
  s.prev_xy.clear();
}

const cv::Mat& KltTracker::tracking_image() const { return state_->tracking; }

const KltStageTimes& KltTracker::last_stage_times() const { return state_->times; }

namespace {
using Clock = std::chrono::steady_clock;
// Milliseconds since *t, and moves *t to now.
double Lap(Clock::time_point* t) {
  const Clock::time_point now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - *t).count();
  *t = now;
  return ms;
}
}  // namespace

const FeatureFrame& KltTracker::TrackFrame(std::int64_t t_ns, const cv::Mat& image,
                                           const cv::Mat& depth) {
  return Track(t_ns, image, depth, PredictionKind::kNone, nullptr, nullptr);
}

const FeatureFrame& KltTracker::TrackFrame(std::int64_t t_ns, const cv::Mat& image,
                                           const Eigen::Matrix3d& R_prev_cur,
                                           const cv::Mat& depth) {
  return Track(t_ns, image, depth, PredictionKind::kRotation, &R_prev_cur, nullptr);
}

const FeatureFrame& KltTracker::TrackFrame(std::int64_t t_ns, const cv::Mat& image,
                                           const std::vector<cv::Point2f>& predicted_px,
                                           const cv::Mat& depth) {
  return Track(t_ns, image, depth, PredictionKind::kPixels, nullptr, &predicted_px);
}

const FeatureFrame& KltTracker::Track(std::int64_t t_ns, const cv::Mat& image,
                                      const cv::Mat& depth, PredictionKind kind,
                                      const Eigen::Matrix3d* R_prev_cur,
                                      const std::vector<cv::Point2f>* predicted_px) {
  State& s = *state_;
  const KltTrackerOptions& o = options_;

  // ---- Validate everything before touching the state, so that a throw leaves it unchanged.
  auto fail = [t_ns](const std::string& what) {
    std::ostringstream os;
    os << "KltTracker::TrackFrame(t_ns=" << t_ns << "): " << what;
    throw std::invalid_argument(os.str());
  };
  if (image.empty()) fail("image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    fail("image must be CV_8UC1 (grey) or CV_8UC3 (BGR), got " + cv::typeToString(image.type()));
  }
  const cv::Size size = image.size();
  auto size_str = [](const cv::Size& z) { return std::to_string(z.width) + "x" + std::to_string(z.height); };
  if (s.has_prev && size != s.prev_size) {
    fail("image size changed mid-sequence from " + size_str(s.prev_size) + " to " + size_str(size));
  }
  if (size.width != camera_->width() || size.height != camera_->height()) {
    fail("image is " + size_str(size) + " but the camera model is " +
         size_str(cv::Size(camera_->width(), camera_->height())));
  }
  if (s.has_prev && t_ns <= s.prev_t_ns) {
    fail("timestamp not after the previous frame's (" + std::to_string(s.prev_t_ns) + ")");
  }
  if (!depth.empty()) CheckDepthMap(depth, size, "KltTracker::TrackFrame");
  if (kind == PredictionKind::kPixels && predicted_px->size() != s.ids.size()) {
    fail("predicted_px has " + std::to_string(predicted_px->size()) +
         " entries, the previous frame has " + std::to_string(s.ids.size()) + " features");
  }
  if (kind == PredictionKind::kRotation && !R_prev_cur->allFinite()) {
    fail("R_prev_cur is not finite");
  }

  // ---- 1. Tracking image.
  KltStageTimes& times = s.times;
  times = KltStageTimes{};
  const Clock::time_point t_start = Clock::now();
  Clock::time_point lap = t_start;
  const cv::Mat* base = &image;
  if (o.dift.enabled && !depth.empty()) {
    s.dift.Compose(image, depth, o.depth_kind, &s.composed);
    base = &s.composed;
  } else if (image.type() == CV_8UC3) {
    cv::cvtColor(image, s.grey, cv::COLOR_BGR2GRAY);
    base = &s.grey;
  }
  if (o.equalize) {
    s.clahe->apply(*base, s.tracking);
  } else {
    base->copyTo(s.tracking);
  }
  times.prepare_ms = Lap(&lap);
  const cv::Size win(o.lk_window_px, o.lk_window_px);
  const int cur_level = cv::buildOpticalFlowPyramid(s.tracking, s.cur_pyr, win, o.lk_max_level);
  times.pyramid_ms = Lap(&lap);
  const double dt_s = s.has_prev ? 1e-9 * static_cast<double>(t_ns - s.prev_t_ns) : 0.0;

  // ---- 2. LK from the previous frame.
  const std::size_t n_prev = s.ids.size();
  s.cur_px.clear();
  s.cur_xy.clear();
  if (s.has_prev && n_prev > 0) {
    int flags = 0;
    if (kind != PredictionKind::kNone) {
      flags = cv::OPTFLOW_USE_INITIAL_FLOW;
      s.cur_px.resize(n_prev);
      for (std::size_t i = 0; i < n_prev; ++i) {
        cv::Point2f p = s.prev_px[i];
        if (kind == PredictionKind::kPixels) {
          const cv::Point2f q = (*predicted_px)[i];
          if (std::isfinite(q.x) && std::isfinite(q.y)) p = q;
        } else {
          const Eigen::Vector3d ray_prev(s.prev_xy[i].x, s.prev_xy[i].y, 1.0);
          Eigen::Vector2d px;
          if (camera_->Project(R_prev_cur->transpose() * ray_prev, &px)) {
            p = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
          }
        }
        s.cur_px[i] = p;
      }
    }
    const int level = std::min(cur_level, s.prev_pyr_level);
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                    o.lk_max_iterations, o.lk_epsilon);
    cv::calcOpticalFlowPyrLK(s.prev_pyr, s.cur_pyr, s.prev_px, s.cur_px, s.status, s.lk_error,
                             win, level, criteria, flags);
    if (o.backward_check) {
      s.back_px.assign(s.prev_px.begin(), s.prev_px.end());
      cv::calcOpticalFlowPyrLK(s.cur_pyr, s.prev_pyr, s.cur_px, s.back_px, s.back_status,
                               s.lk_error, win, level, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
    }
    s.keep.assign(n_prev, 0);
    s.cur_xy.resize(n_prev);
    const double max_back2 = o.backward_max_error_px * o.backward_max_error_px;
    for (std::size_t i = 0; i < n_prev; ++i) {
      if (!s.status[i]) continue;
      const Eigen::Vector2d px(s.cur_px[i].x, s.cur_px[i].y);
      if (!camera_->IsInImage(px, o.border_px)) continue;
      if (o.backward_check) {
        const cv::Point2f d = s.back_px[i] - s.prev_px[i];
        if (!s.back_status[i] || d.dot(d) > max_back2) continue;
      }
      Eigen::Vector2d xy;
      if (!camera_->LiftToPlane(px, &xy)) continue;
      s.cur_xy[i] = cv::Point2d(xy.x(), xy.y());
      s.keep[i] = 1;
    }
    s.Compact(true);
    times.lk_ms = Lap(&lap);

    // ---- 3. Fundamental-matrix RANSAC on undistorted points.
    if (o.fundamental_ransac) {
      RejectWithFundamental(s.prev_xy, s.cur_xy, o.ransac, &s.keep, &s.ransac_a, &s.ransac_b);
      s.Compact(true);
    }
    times.ransac_ms = Lap(&lap);
    for (int& len : s.lengths) ++len;
  } else {
    s.ids.clear();
    s.lengths.clear();
    s.prev_px.clear();
    s.prev_xy.clear();
  }

  // ---- 4. Min-distance mask; longer tracks win.
  s.mask.create(size, CV_8UC1);
  s.mask.setTo(0);
  const int b = static_cast<int>(std::ceil(o.border_px));
  if (size.width > 2 * b && size.height > 2 * b) {
    s.mask(cv::Rect(b, b, size.width - 2 * b, size.height - 2 * b)).setTo(255);
  }
  const std::size_t n_tracked = s.ids.size();
  s.order.resize(n_tracked);
  std::iota(s.order.begin(), s.order.end(), std::size_t{0});
  std::sort(s.order.begin(), s.order.end(), [&s](std::size_t a, std::size_t c) {
    return s.lengths[a] != s.lengths[c] ? s.lengths[a] > s.lengths[c] : s.ids[a] < s.ids[c];
  });
  s.keep.assign(n_tracked, 0);
  const int radius = static_cast<int>(std::lround(o.min_distance_px));
  for (std::size_t i : s.order) {
    const cv::Point p(cvRound(s.cur_px[i].x), cvRound(s.cur_px[i].y));
    if (p.x < 0 || p.y < 0 || p.x >= size.width || p.y >= size.height) continue;
    if (s.mask.at<unsigned char>(p) != 255) continue;
    s.keep[i] = 1;
    if (radius > 0) cv::circle(s.mask, p, radius, cv::Scalar(0), cv::FILLED);
  }
  s.Compact(true);

  // ---- 5. New corners.
  const int n_new = o.max_features - static_cast<int>(s.ids.size());
  auto detect = [&](const cv::Mat& mask, int n, std::vector<cv::Point2f>* px) {
    if (!o.equalize) {
      s.detector.Detect(s.tracking, mask, n, px);
    } else if (!o.detect_on_equalized) {
      s.detector.Detect(*base, mask, n, px);
    } else {
      // Ranked on the CLAHE image, floored on the unequalized one (CLAHE's grey levels are not
      // absolute: it stretches noise on a blank wall to full contrast).
      s.detector.Detect(s.tracking, *base, mask, n, px);
    }
  };
  s.new_px.clear();
  if (n_new > 0 && o.occlusion_edges.ratio > 0.0 && !depth.empty()) {
    // Away from the map's occlusion edges first; corners on them only where nothing else is
    // left (on a blank wall they may be all there is).
    s.edges.Compute(depth, o.depth_kind, size, &s.edge_mask);
    cv::bitwise_and(s.mask, s.edge_mask, s.edge_mask);
    detect(s.edge_mask, n_new, &s.new_px);
    const int rest = n_new - static_cast<int>(s.new_px.size());
    if (rest > 0) {
      if (radius > 0) {
        for (const cv::Point2f& p : s.new_px)
          cv::circle(s.mask, cv::Point(cvRound(p.x), cvRound(p.y)), radius, cv::Scalar(0),
                     cv::FILLED);
      }
      detect(s.mask, rest, &s.edge_px);
      s.new_px.insert(s.new_px.end(), s.edge_px.begin(), s.edge_px.end());
    }
  } else if (n_new > 0) {
    detect(s.mask, n_new, &s.new_px);
  }
  const std::size_t n_kept = s.ids.size();
  for (const cv::Point2f& p : s.new_px) {
    Eigen::Vector2d xy;
    if (!camera_->LiftToPlane(Eigen::Vector2d(p.x, p.y), &xy)) continue;
    s.ids.push_back(s.next_id++);
    s.lengths.push_back(1);
    s.prev_px.push_back(p);
    s.prev_xy.emplace_back(xy.x(), xy.y());
    s.cur_px.push_back(p);
    s.cur_xy.emplace_back(xy.x(), xy.y());
  }

  times.detect_ms = Lap(&lap);

  // ---- 6. Output.
  FeatureFrame& out = s.out;
  out.t_ns = t_ns;
  out.has_depth = !depth.empty() && o.depth_sampling != DepthSampling::kNone;
  out.features.resize(s.ids.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < s.ids.size(); ++i) {
    TrackedFeature& f = out.features[i];
    f.id = s.ids[i];
    f.track_length = s.lengths[i];
    f.pixel = Eigen::Vector2d(s.cur_px[i].x, s.cur_px[i].y);
    f.normalized_point = Eigen::Vector3d(s.cur_xy[i].x, s.cur_xy[i].y, 1.0);
    if (i < n_kept && dt_s > 0.0) {
      f.pixel_velocity = Eigen::Vector2d(s.cur_px[i].x - s.prev_px[i].x,
                                         s.cur_px[i].y - s.prev_px[i].y) / dt_s;
      f.normalized_velocity = Eigen::Vector2d(s.cur_xy[i].x - s.prev_xy[i].x,
                                              s.cur_xy[i].y - s.prev_xy[i].y) / dt_s;
    } else {
      f.pixel_velocity.setZero();
      f.normalized_velocity.setZero();
    }
    f.depth_value = out.has_depth
                        ? SampleDepth(depth, o.depth_kind, o.depth_sampling, f.pixel, size)
                        : nan;
  }

  times.output_ms = Lap(&lap);
  times.total_ms = std::chrono::duration<double, std::milli>(lap - t_start).count();

  // ---- The current frame becomes the previous one.
  std::swap(s.prev_px, s.cur_px);
  std::swap(s.prev_xy, s.cur_xy);
  std::swap(s.prev_pyr, s.cur_pyr);
  s.prev_pyr_level = cur_level;
  s.prev_t_ns = t_ns;
  s.prev_size = size;
  s.has_prev = true;
  return out;
}

}  // namespace mdevio
