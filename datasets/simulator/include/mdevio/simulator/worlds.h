// Builders for the simulator's worlds: rooms, a corridor, a stairwell and a city block.
// richness in [0, 1] dials texture contrast and poster density, from rich (1) to nearly
// uniform walls with sparse posters (~0.05). Deterministic for a seed.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/simulator/world.h"

namespace mdevio::sim {

struct TextureStyle {
  double richness = 1.0;
  int texture_size = 512;  // texels per side of every generated texture
  uint64_t seed = 1;
};

// A closed room [lo, hi] with floor, ceiling and four walls; clutter boxes and steps stand
// along the walls, outside keep_out (the region the trajectory uses, plus a margin).
struct RoomSpec {
  Eigen::Vector3d lo = Eigen::Vector3d(0, 0, 0);
  Eigen::Vector3d hi = Eigen::Vector3d(8, 6, 3);
  Eigen::Vector3d keep_out_lo = Eigen::Vector3d(1.5, 1.5, 0);
  Eigen::Vector3d keep_out_hi = Eigen::Vector3d(6.5, 4.5, 3);
  int clutter_boxes = 10;
  // Walls x = lo, x = hi, y = lo, y = hi made nearly blank (richness 0.02, no posters).
  std::array<bool, 4> blank_wall{{false, false, false, false}};
};
World MakeRoom(const RoomSpec& spec, const TextureStyle& style);

// Corridor along +x: x in [0, length], y in [-width/2, width/2], z in [0, height]; doors,
// posters and ceiling lights on nearly uniform walls (use a low richness).
World MakeCorridor(double length_m, double width_m, double height_m, const TextureStyle& style);

// Square shaft [-half, half]^2 x [0, height] with a square spiral of stair slabs along the
// walls (inner edge at |x| or |y| = half - 1 m); the central column stays free.
World MakeStairwell(double half_m, double height_m, const TextureStyle& style);

// One city block [-bx, bx] x [-by, by] lined with building facades, a ring street of width
// street_m around it, and facades across the street; lane markings on the asphalt.
World MakeCityBlock(double bx_m, double by_m, double street_m, const TextureStyle& style);

}  // namespace mdevio::sim
