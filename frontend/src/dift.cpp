#include "mdevio/frontend/dift.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace mdevio {

void DiftOptions::Validate() const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("DiftOptions: field '" + field + "' " + what);
  };
  if (!(low_percentile >= 0.0 && low_percentile < 1.0)) {
    fail("low_percentile", "must be in [0, 1), got " + std::to_string(low_percentile));
  }
  if (!(high_percentile > low_percentile && high_percentile <= 1.0)) {
    fail("high_percentile", "must be in (low_percentile, 1], got " + std::to_string(high_percentile));
  }
}

double Percentile(float* begin, float* end, double p) {
  const std::ptrdiff_t n = end - begin;
  const double idx = p * static_cast<double>(n - 1);
  const std::ptrdiff_t k = std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(idx), n - 1);
  std::nth_element(begin, begin + k, end);
  const double a = begin[k];
  const double frac = idx - static_cast<double>(k);
  if (frac <= 0.0 || k + 1 >= n) return a;
  const double b = *std::min_element(begin + k + 1, end);
  return a + frac * (b - a);
}

namespace {

// Exact order statistics of [v, v + n) without sorting it all: a histogram over [lo, hi] finds
// the bin holding each wanted rank, and only that bin's values are partially sorted. The bin
// index is monotonic in the value, so ranks carry over exactly. ~4x faster than nth_element on
// a 752x480 map.
class OrderStatistics {
 public:
  static constexpr int kBins = 4096;

  void Build(const float* v, std::size_t n, float lo, float hi) {
    v_ = v;
    n_ = n;
    lo_ = lo;
    scale_ = hi > lo ? kBins / (static_cast<double>(hi) - lo) : 0.0;
    counts_.assign(kBins + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++counts_[Bin(v[i]) + 1];
    for (int b = 0; b < kBins; ++b) counts_[b + 1] += counts_[b];  // counts_[b] = # in bins < b
  }

  // The percentiles p[0], p[1] (linear interpolation between order statistics, as Percentile()),
  // with one pass over the data for the (at most four) bins the wanted ranks fall in.
  void Percentiles(const double p[2], double out[2]) {
    std::size_t ranks[4];
    double fracs[2];
    for (int j = 0; j < 2; ++j) {
      const double idx = p[j] * static_cast<double>(n_ - 1);
      ranks[2 * j] = std::min(static_cast<std::size_t>(idx), n_ - 1);
      ranks[2 * j + 1] = std::min(ranks[2 * j] + 1, n_ - 1);
      fracs[j] = idx - static_cast<double>(ranks[2 * j]);
    }
    int bins[4];
    for (int r = 0; r < 4; ++r) {
      bins[r] = static_cast<int>(std::upper_bound(counts_.begin(), counts_.end(), ranks[r]) - counts_.begin()) - 1;
    }
    for (auto& s : scratch_) s.clear();
    for (std::size_t i = 0; i < n_; ++i) {
      const int b = Bin(v_[i]);
      for (int r = 0; r < 4; ++r) {
        if (b == bins[r]) {
          scratch_[r].push_back(v_[i]);
          break;  // the first slot with this bin collects it; others look it up there
        }
      }
    }
    float value[4];
    for (int r = 0; r < 4; ++r) {
      int slot = r;  // the first slot with this bin holds its values
      for (int q = 0; q < 4; ++q) {
        if (bins[q] == bins[r]) {
          slot = q;
          break;
        }
      }
      std::vector<float>& sv = scratch_[slot];
      const std::size_t k = ranks[r] - counts_[bins[r]];
      std::nth_element(sv.begin(), sv.begin() + k, sv.end());
      value[r] = sv[k];
    }
    for (int j = 0; j < 2; ++j) {
      const double a = value[2 * j];
      out[j] = fracs[j] <= 0.0 ? a : a + fracs[j] * (static_cast<double>(value[2 * j + 1]) - a);
    }
  }

 private:
  int Bin(float x) const {
    return std::min(kBins - 1, static_cast<int>((static_cast<double>(x) - lo_) * scale_));
  }
  const float* v_ = nullptr;
  std::size_t n_ = 0;
  double lo_ = 0.0, scale_ = 0.0;
  std::vector<std::size_t> counts_;
  std::vector<float> scratch_[4];
};

}  // namespace

struct DiftComposer::Scratch {
  OrderStatistics order;
};

DiftComposer::DiftComposer(const DiftOptions& options)
    : options_(options), scratch_(std::make_unique<Scratch>()) {
  options_.Validate();
}

DiftComposer::~DiftComposer() = default;
DiftComposer::DiftComposer(DiftComposer&&) noexcept = default;
DiftComposer& DiftComposer::operator=(DiftComposer&&) noexcept = default;

void DiftComposer::NormalizeDepth(const cv::Mat& depth, DepthKind kind, cv::Mat* d_u8) {
  CheckDepthMap(depth, depth.size(), "DiftComposer::NormalizeDepth");
  const bool invert = (options_.variant == DiftVariant::kInverse) != (kind == DepthKind::kInverse);
  const unsigned char far_value = options_.variant == DiftVariant::kInverse ? 0 : 255;

  // Pass 1: the variant's quantity of every valid pixel.
  const std::size_t n_pixels = depth.total();
  if (values_.size() < n_pixels) values_.resize(n_pixels);
  std::size_t n = 0;
  float q_min = std::numeric_limits<float>::infinity(), q_max = 0.0f;
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (!IsValidDepth(row[u])) continue;
      const float q = invert ? 1.0f / row[u] : row[u];
      if (!IsValidDepth(q)) continue;
      values_[n++] = q;
      q_min = std::min(q_min, q);
      q_max = std::max(q_max, q);
    }
  }
  d_u8->create(depth.size(), CV_8UC1);
  if (n == 0) {
    low_ = high_ = std::numeric_limits<double>::quiet_NaN();
    d_u8->setTo(far_value);
    return;
  }
  OrderStatistics& order = scratch_->order;
  order.Build(values_.data(), n, q_min, q_max);
  const double p[2] = {options_.low_percentile, options_.high_percentile};
  double lo_hi[2];
  order.Percentiles(p, lo_hi);
  low_ = lo_hi[0];
  high_ = lo_hi[1];
  if (!(high_ > low_)) {
    d_u8->setTo(far_value);
    return;
  }

  // Pass 2: clamp and map to 8 bit.
  const double lo = low_, hi = high_, scale = 255.0 / (hi - lo);
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    unsigned char* out = d_u8->ptr<unsigned char>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const float q = IsValidDepth(row[u]) ? (invert ? 1.0f / row[u] : row[u]) : 0.0f;
      if (!IsValidDepth(q)) {
        out[u] = far_value;
        continue;
      }
      const double c = std::min(std::max(static_cast<double>(q), lo), hi);
      // The argument is >= 0.5, so truncation is floor (and avoids a libm call per pixel).
      out[u] = static_cast<unsigned char>((c - lo) * scale + 0.5);
    }
  }
}

void DiftComposer::Compose(const cv::Mat& image, const cv::Mat& depth, DepthKind kind,
                           cv::Mat* tracking_image) {
  if (image.empty()) throw std::invalid_argument("DiftComposer::Compose: image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    throw std::invalid_argument("DiftComposer::Compose: image must be CV_8UC1 or CV_8UC3 (BGR), got " +
                                cv::typeToString(image.type()));
  }
  if (tracking_image == &image || (tracking_image->data != nullptr && tracking_image->data == image.data)) {
    throw std::invalid_argument("DiftComposer::Compose: tracking_image may not alias image");
  }
  CheckDepthMap(depth, image.size(), "DiftComposer::Compose");
  NormalizeDepth(depth, kind, &d_u8_);
  const cv::Mat* d = &d_u8_;
  if (d_u8_.size() != image.size()) {
    cv::resize(d_u8_, d_resized_, image.size(), 0.0, 0.0, cv::INTER_LINEAR);
    d = &d_resized_;
  }
  tracking_image->create(image.size(), CV_8UC1);
  for (int v = 0; v < image.rows; ++v) {
    const unsigned char* dv = d->ptr<unsigned char>(v);
    unsigned char* out = tracking_image->ptr<unsigned char>(v);
    if (image.type() == CV_8UC1) {
      const unsigned char* in = image.ptr<unsigned char>(v);
      for (int u = 0; u < image.cols; ++u) {
        out[u] = static_cast<unsigned char>((886u * in[u] + 114u * dv[u] + 500u) / 1000u);
      }
    } else {
      const unsigned char* in = image.ptr<unsigned char>(v);  // B G R
      for (int u = 0; u < image.cols; ++u) {
        const unsigned g = in[3 * u + 1], r = in[3 * u + 2];
        out[u] = static_cast<unsigned char>((299u * r + 587u * g + 114u * dv[u] + 500u) / 1000u);
      }
    }
  }
}

}  // namespace mdevio
