// Procedural texture patterns (all CV_32F, square power-of-two, values in [0, 1]).
// Tileable patterns (noise, bricks, tiles) repeat seamlessly so walls of any size can
// use them with TextureWrap::kRepeat; posters are single images (kClamp).
// Every generator is deterministic for its seed.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace mdevio::sim {

// Multi-octave value noise on a periodic lattice: octave k has base_cells * 2^k cells
// across the image and amplitude persistence^k. Normalized to [0, 1].
cv::Mat FractalNoise(int size, int base_cells, int octaves, double persistence, uint64_t seed);

// Running-bond brick wall with per-brick brightness, dark mortar and fine grain.
cv::Mat Bricks(int size, int bricks_per_row, uint64_t seed);

// Square floor tiles with per-tile brightness and grout lines.
cv::Mat Tiles(int size, int tiles_per_side, uint64_t seed);

// A poster: random shapes, stripes and text on a light background (corners for KLT).
cv::Mat Poster(int size, uint64_t seed);

// mean + contrast * (pattern - 0.5), clamped to [0, 1]: how texture richness is dialled.
cv::Mat WithContrast(const cv::Mat& pattern, double mean, double contrast);

}  // namespace mdevio::sim
