#include "mdevio/simulator/procedural_textures.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace mdevio::sim {
namespace {

void Normalize01(cv::Mat& m) {
  double lo = 0, hi = 0;
  cv::minMaxLoc(m, &lo, &hi);
  if (hi - lo < 1e-12) {
    m.setTo(0.5);
    return;
  }
  m = (m - lo) / (hi - lo);
}

float Smooth(float a) { return a * a * (3.0f - 2.0f * a); }

// One octave of periodic value noise, added into out with weight amp.
void AddValueNoiseOctave(cv::Mat& out, int cells, float amp, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> lattice(static_cast<size_t>(cells) * static_cast<size_t>(cells));
  for (float& v : lattice) v = u(rng);
  const int n = out.rows;
  const float step = static_cast<float>(cells) / static_cast<float>(n);
  for (int y = 0; y < n; ++y) {
    const float gy = (static_cast<float>(y) + 0.5f) * step;
    const int y0 = static_cast<int>(gy) % cells;
    const int y1 = (y0 + 1) % cells;
    const float ay = Smooth(gy - std::floor(gy));
    float* row = out.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      const float gx = (static_cast<float>(x) + 0.5f) * step;
      const int x0 = static_cast<int>(gx) % cells;
      const int x1 = (x0 + 1) % cells;
      const float ax = Smooth(gx - std::floor(gx));
      const float a = lattice[static_cast<size_t>(y0 * cells + x0)];
      const float b = lattice[static_cast<size_t>(y0 * cells + x1)];
      const float c = lattice[static_cast<size_t>(y1 * cells + x0)];
      const float d = lattice[static_cast<size_t>(y1 * cells + x1)];
      const float top = a + ax * (b - a);
      const float bot = c + ax * (d - c);
      row[x] += amp * (top + ay * (bot - top));
    }
  }
}

}  // namespace

cv::Mat FractalNoise(int size, int base_cells, int octaves, double persistence, uint64_t seed) {
  std::mt19937_64 rng(seed);
  cv::Mat out(size, size, CV_32F, cv::Scalar(0));
  float amp = 1.0f;
  int cells = base_cells;
  for (int k = 0; k < octaves && cells <= size; ++k) {
    AddValueNoiseOctave(out, cells, amp, rng);
    amp *= static_cast<float>(persistence);
    cells *= 2;
  }
  Normalize01(out);
  return out;
}

cv::Mat Bricks(int size, int bricks_per_row, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> shade(0.35f, 0.75f);
  const int bw = size / bricks_per_row;
  const int bh = std::max(2, bw / 2);
  const int rows = size / bh;
  const int mortar = std::max(1, bw / 16);
  cv::Mat out(size, size, CV_32F, cv::Scalar(0.85));  // mortar
  for (int r = 0; r < rows; ++r) {
    const int shift = (r % 2) * bw / 2;
    for (int c = 0; c <= bricks_per_row; ++c) {
      const float v = shade(rng);
      const int x0 = c * bw - shift + mortar;
      const int x1 = x0 + bw - 2 * mortar;
      for (int y = r * bh + mortar; y < (r + 1) * bh - mortar && y < size; ++y) {
        float* row = out.ptr<float>(y);
        for (int x = x0; x < x1; ++x) row[((x % size) + size) % size] = v;
      }
    }
  }
  cv::Mat grain = FractalNoise(size, 16, 4, 0.6, seed ^ 0x9e3779b97f4a7c15ULL);
  out = 0.8 * out + 0.2 * grain;
  Normalize01(out);
  return out;
}

cv::Mat Tiles(int size, int tiles_per_side, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> shade(0.3f, 0.8f);
  const int tw = size / tiles_per_side;
  const int grout = std::max(1, tw / 20);
  cv::Mat out(size, size, CV_32F, cv::Scalar(0.15));
  for (int ty = 0; ty < tiles_per_side; ++ty) {
    for (int tx = 0; tx < tiles_per_side; ++tx) {
      const float v = shade(rng);
      out(cv::Rect(tx * tw + grout, ty * tw + grout, tw - 2 * grout, tw - 2 * grout)).setTo(v);
    }
  }
  cv::Mat grain = FractalNoise(size, 32, 3, 0.5, seed ^ 0x51a2b3c4d5e6f708ULL);
  out = 0.85 * out + 0.15 * grain;
  Normalize01(out);
  return out;
}

cv::Mat Poster(int size, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat img(size, size, CV_8U, cv::Scalar(220));
  const int s = size;
  auto rnd = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  const int shapes = 10 + static_cast<int>(u(rng) * 10);
  for (int i = 0; i < shapes; ++i) {
    const cv::Scalar color(rnd(0, 200));
    const cv::Point c(static_cast<int>(rnd(0.1, 0.9) * s), static_cast<int>(rnd(0.1, 0.9) * s));
    const int r = static_cast<int>(rnd(0.03, 0.15) * s);
    switch (static_cast<int>(u(rng) * 3)) {
      case 0: cv::circle(img, c, r, color, cv::FILLED, cv::LINE_AA); break;
      case 1: cv::rectangle(img, c, c + cv::Point(r, static_cast<int>(r * rnd(0.5, 2.0))), color, cv::FILLED); break;
      default: {
        std::vector<cv::Point> tri{c, c + cv::Point(r, 0), c + cv::Point(r / 2, -r)};
        cv::fillConvexPoly(img, tri, color, cv::LINE_AA);
      }
    }
  }
  static const char* kWords[] = {"MDE", "VIO", "EXIT", "LAB 3", "42", "KEEP", "OPEN", "ZONE B", "2026", "INFO"};
  for (int i = 0; i < 4; ++i) {
    const std::string word = kWords[static_cast<size_t>(u(rng) * 10) % 10];
    const double scale = rnd(0.8, 2.0) * s / 256.0;
    cv::putText(img, word, cv::Point(static_cast<int>(rnd(0.02, 0.5) * s), static_cast<int>(rnd(0.15, 0.95) * s)),
                cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(rnd(0, 60)), std::max(1, static_cast<int>(2 * scale)),
                cv::LINE_AA);
  }
  cv::rectangle(img, cv::Rect(0, 0, s, s), cv::Scalar(30), std::max(2, s / 64));  // frame
  cv::Mat out;
  img.convertTo(out, CV_32F, 1.0 / 255.0);
  return out;
}

cv::Mat WithContrast(const cv::Mat& pattern, double mean, double contrast) {
  cv::Mat out = mean + contrast * (pattern - 0.5);
  cv::min(cv::max(out, 0.0), 1.0, out);
  return out;
}

}  // namespace mdevio::sim
