// Sensor and depth faults for mdevio_vio (fault_injection.h).
#include "fault_injection.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <opencv2/imgproc.hpp>

namespace mdevio::vio {
namespace {

std::vector<double> SplitNumbers(const std::string& arg, const std::string& value) {
  std::vector<double> out;
  std::stringstream ss(value);
  std::string item;
  while (std::getline(ss, item, ':')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v))
      throw std::invalid_argument("--fault " + arg + ": '" + item + "' is not a finite number");
    out.push_back(v);
  }
  return out;
}

double Probability(const std::string& arg, const std::vector<double>& v) {
  if (!(v[0] >= 0.0 && v[0] <= 1.0))
    throw std::invalid_argument("--fault " + arg + ": the probability must be in [0, 1]");
  return v[0];
}

double NonNegative(const std::string& arg, double v, const char* what) {
  if (!(v >= 0.0))
    throw std::invalid_argument("--fault " + arg + ": " + what + " must be >= 0");
  return v;
}

// The depth faults, around any provider.
class FaultyDepthProvider : public depth::DepthProvider {
 public:
  FaultyDepthProvider(const FaultSpec& spec, uint64_t seed,
                      std::unique_ptr<depth::DepthProvider> inner)
      : spec_(spec), rng_(seed * 7919 + 17), inner_(std::move(inner)) {}

  depth::DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // One draw per fault and frame, in a fixed order, so each fault's frames do not depend on
    // the others' probabilities.
    const bool do_throw = u(rng_) < spec_.depth_throw;
    const bool do_nan = u(rng_) < spec_.depth_nan;
    const bool do_garbage = u(rng_) < spec_.depth_garbage;
    const uint64_t garbage_seed = rng_();
    const auto t0 = std::chrono::steady_clock::now();
    depth::DepthPrediction p = inner_->Predict(image, t_ns);
    if (spec_.depth_slow > 1.0) {
      const auto spent = std::chrono::steady_clock::now() - t0;
      std::this_thread::sleep_for(spent * (spec_.depth_slow - 1.0));
    }
    if (do_throw)
      throw std::runtime_error(name() + ": injected failure at t_ns " + std::to_string(t_ns));
    if (p.map.empty()) return p;
    if (do_nan) p.map.setTo(std::nanf(""));
    if (do_garbage) {
      cv::RNG r(garbage_seed);
      r.fill(p.map, cv::RNG::UNIFORM, 0.01, 10.0);
    }
    return p;
  }
  std::string name() const override { return "faulty(" + inner_->name() + ")"; }
  double latency_s() const override { return inner_->latency_s() * spec_.depth_slow; }

 private:
  FaultSpec spec_;
  std::mt19937_64 rng_;
  std::unique_ptr<depth::DepthProvider> inner_;
};

}  // namespace

bool FaultSpec::any() const {
  return drop_frames > 0 || imu_gap_at_s >= 0 || acc_bias_step_at_s >= 0 ||
         black_frame_at_s >= 0 || blur_at_s >= 0 || any_depth() || depth_slow != 1.0;
}

std::string FaultSpec::Describe() const {
  std::ostringstream os;
  os.precision(4);
  if (drop_frames > 0) os << "fault: " << drop_frames * 100 << " % of frames dropped\n";
  if (imu_gap_at_s >= 0)
    os << "fault: no IMU samples in [" << imu_gap_at_s << ", " << imu_gap_at_s + imu_gap_s
       << ") s\n";
  if (acc_bias_step_at_s >= 0)
    os << "fault: accelerometer bias step of " << acc_bias_step << " m/s^2 per axis at "
       << acc_bias_step_at_s << " s\n";
  if (black_frame_at_s >= 0) os << "fault: a black frame at " << black_frame_at_s << " s\n";
  if (blur_at_s >= 0)
    os << "fault: " << blur_length_px << " px motion blur in [" << blur_at_s << ", "
       << blur_at_s + blur_s << ") s\n";
  if (depth_nan > 0) os << "fault: depth maps all NaN with probability " << depth_nan << "\n";
  if (depth_garbage > 0)
    os << "fault: depth maps replaced by noise with probability " << depth_garbage << "\n";
  if (depth_throw > 0) os << "fault: depth provider throws with probability " << depth_throw << "\n";
  if (depth_slow != 1.0) os << "fault: depth provider " << depth_slow << "x slower\n";
  return os.str();
}

FaultSpec ParseFaults(const std::vector<std::string>& args) {
  FaultSpec s;
  for (const std::string& arg : args) {
    const size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : arg.substr(eq + 1);
    const bool optional_p = name == "depth_nan" || name == "depth_garbage" || name == "depth_throw";
    if (value.empty() && !optional_p)
      throw std::invalid_argument("--fault " + arg + ": needs a value (" + name + "=...)");
    const std::vector<double> v =
        value.empty() ? std::vector<double>{1.0} : SplitNumbers(arg, value);
    auto need = [&](size_t lo, size_t hi) {
      if (v.size() < lo || v.size() > hi)
        throw std::invalid_argument("--fault " + arg + ": expected " + std::to_string(lo) +
                                    (hi > lo ? "-" + std::to_string(hi) : "") +
                                    " ':'-separated values");
    };
    if (name == "drop_frames") {
      need(1, 1);
      s.drop_frames = Probability(arg, v);
      if (s.drop_frames >= 1.0)
        throw std::invalid_argument("--fault " + arg + ": dropping every frame leaves nothing");
    } else if (name == "imu_gap") {
      need(2, 2);
      s.imu_gap_at_s = NonNegative(arg, v[0], "the start");
      s.imu_gap_s = NonNegative(arg, v[1], "the duration");
    } else if (name == "acc_bias_step") {
      need(2, 2);
      s.acc_bias_step_at_s = NonNegative(arg, v[0], "the time");
      s.acc_bias_step = v[1];
    } else if (name == "black_frame") {
      need(1, 1);
      s.black_frame_at_s = NonNegative(arg, v[0], "the time");
    } else if (name == "blur") {
      need(2, 3);
      s.blur_at_s = NonNegative(arg, v[0], "the start");
      s.blur_s = NonNegative(arg, v[1], "the duration");
      if (v.size() == 3) {
        if (!(v[2] >= 3 && v[2] <= 201))
          throw std::invalid_argument("--fault " + arg + ": the kernel length must be 3-201 px");
        s.blur_length_px = static_cast<int>(v[2]);
      }
    } else if (name == "depth_nan") {
      need(1, 1);
      s.depth_nan = Probability(arg, v);
    } else if (name == "depth_garbage") {
      need(1, 1);
      s.depth_garbage = Probability(arg, v);
    } else if (name == "depth_throw") {
      need(1, 1);
      s.depth_throw = Probability(arg, v);
    } else if (name == "depth_slow") {
      need(1, 1);
      if (!(v[0] >= 1.0 && v[0] <= 1000.0))
        throw std::invalid_argument("--fault " + arg + ": the factor must be in [1, 1000]");
      s.depth_slow = v[0];
    } else {
      throw std::invalid_argument("--fault " + arg + ": unknown fault '" + name +
                                  "' (drop_frames, imu_gap, acc_bias_step, black_frame, blur, "
                                  "depth_nan, depth_garbage, depth_throw, depth_slow)");
    }
  }
  return s;
}

FaultCounts ApplyFaults(const FaultSpec& spec, uint64_t seed, VioInput* input) {
  FaultCounts c;
  if (!spec.any() || input->frame_t_ns.empty()) return c;
  const int64_t t0 = input->frame_t_ns.front();
  auto rel = [t0](int64_t t) { return (t - t0) * 1e-9; };

  // IMU: the gap and the bias step (IMU clock ~ image clock here; td is at most a few ms).
  if (spec.imu_gap_at_s >= 0 || spec.acc_bias_step_at_s >= 0) {
    std::vector<ImuSample> kept;
    kept.reserve(input->imu_samples.size());
    for (ImuSample s : input->imu_samples) {
      const double t = rel(s.t_ns);
      if (spec.imu_gap_at_s >= 0 && t >= spec.imu_gap_at_s &&
          t < spec.imu_gap_at_s + spec.imu_gap_s) {
        ++c.imu_samples_removed;
        continue;
      }
      if (spec.acc_bias_step_at_s >= 0 && t >= spec.acc_bias_step_at_s)
        s.acc += Eigen::Vector3d::Constant(spec.acc_bias_step);
      kept.push_back(s);
    }
    input->imu_samples = std::move(kept);
    if (input->imu_samples.empty())
      throw std::invalid_argument("--fault imu_gap: the gap removes every IMU sample");
  }

  // Frames: which of the original frames survive, and which are black or blurred.
  const size_t n = input->frame_t_ns.size();
  std::vector<size_t> kept;
  kept.reserve(n);
  std::mt19937_64 rng(seed * 104729 + 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  size_t black = n;
  if (spec.black_frame_at_s >= 0) {
    double best = 1e300;
    for (size_t k = 0; k < n; ++k) {
      const double d = std::abs(rel(input->frame_t_ns[k]) - spec.black_frame_at_s);
      if (d < best) best = d, black = k;
    }
  }
  for (size_t k = 0; k < n; ++k) {
    const bool drop = k > 0 && spec.drop_frames > 0 && u(rng) < spec.drop_frames && k != black;
    if (drop) {
      ++c.frames_dropped;
      continue;
    }
    kept.push_back(k);
  }
  std::vector<int64_t> stamps;
  std::vector<char> is_black, is_blurred;
  for (size_t k : kept) {
    stamps.push_back(input->frame_t_ns[k]);
    const double t = rel(input->frame_t_ns[k]);
    is_black.push_back(k == black);
    is_blurred.push_back(spec.blur_at_s >= 0 && t >= spec.blur_at_s &&
                         t < spec.blur_at_s + spec.blur_s);
    c.black_frames += k == black;
    c.blurred_frames += is_blurred.back();
  }
  input->frame_t_ns = std::move(stamps);
  auto image = input->image;
  auto depth_gt = input->depth_gt;
  // A horizontal-diagonal streak, as a fast pan leaves it.
  const int len = spec.blur_length_px;
  cv::Mat kernel = cv::Mat::zeros(len, len, CV_32F);
  cv::line(kernel, cv::Point(0, len / 3), cv::Point(len - 1, len - 1 - len / 3), cv::Scalar(1.0),
           1, cv::LINE_AA);
  kernel /= cv::sum(kernel)[0];
  input->image = [image, kept, is_black, is_blurred, kernel](size_t k) {
    cv::Mat im = image(kept.at(k));
    if (is_black[k]) return cv::Mat(im.size(), im.type(), cv::Scalar::all(0));
    if (is_blurred[k]) {
      cv::Mat out;
      cv::filter2D(im, out, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
      return out;
    }
    return im;
  };
  if (depth_gt) input->depth_gt = [depth_gt, kept](size_t k) { return depth_gt(kept.at(k)); };
  return c;
}

std::unique_ptr<depth::DepthProvider> WithDepthFaults(const FaultSpec& spec, uint64_t seed,
                                                      std::unique_ptr<depth::DepthProvider> inner) {
  if (!inner || (!spec.any_depth() && spec.depth_slow == 1.0)) return inner;
  return std::make_unique<FaultyDepthProvider>(spec, seed, std::move(inner));
}

}  // namespace mdevio::vio
