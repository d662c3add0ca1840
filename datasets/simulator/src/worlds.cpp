#include "mdevio/simulator/worlds.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "mdevio/simulator/procedural_textures.h"

namespace mdevio::sim {
namespace {

using Eigen::Vector3d;
const Vector3d kX = Vector3d::UnitX(), kY = Vector3d::UnitY(), kZ = Vector3d::UnitZ();

// The textures every world draws from, generated once per world.
struct Palette {
  int wall_noise, wall_coarse, bricks, tiles, floor, ceiling, blank, concrete;
  std::vector<int> posters;
};

Palette MakePalette(World& w, const TextureStyle& s, int num_posters) {
  const int n = s.texture_size;
  const double c = 0.05 + 0.85 * std::clamp(s.richness, 0.0, 1.0);  // contrast of patterns
  uint64_t seed = s.seed * 1000003ULL;
  auto add = [&](cv::Mat m, TextureWrap wrap) { return w.AddTexture(Texture(m, wrap)); };
  Palette p;
  p.wall_noise = add(WithContrast(FractalNoise(n, 4, 7, 0.6, ++seed), 0.6, c), TextureWrap::kRepeat);
  p.wall_coarse = add(WithContrast(FractalNoise(n, 2, 6, 0.5, ++seed), 0.55, c), TextureWrap::kRepeat);
  p.bricks = add(WithContrast(Bricks(n, 8, ++seed), 0.5, c), TextureWrap::kRepeat);
  p.tiles = add(WithContrast(Tiles(n, 8, ++seed), 0.5, c), TextureWrap::kRepeat);
  p.floor = add(WithContrast(FractalNoise(n, 8, 6, 0.65, ++seed), 0.45, 0.5 * c + 0.1), TextureWrap::kRepeat);
  p.ceiling = add(WithContrast(FractalNoise(n, 4, 5, 0.5, ++seed), 0.8, 0.3 * c), TextureWrap::kRepeat);
  // Nearly blank: a faint large-scale shading only, under the sensor noise at pixel scale.
  p.blank = add(WithContrast(FractalNoise(n, 2, 3, 0.4, ++seed), 0.7, 0.03), TextureWrap::kRepeat);
  p.concrete = add(WithContrast(FractalNoise(n, 8, 7, 0.7, ++seed), 0.5, 0.6 * c + 0.05), TextureWrap::kRepeat);
  for (int i = 0; i < num_posters; ++i) p.posters.push_back(add(Poster(n, ++seed), TextureWrap::kClamp));
  return p;
}

// Posters on a wall face (origin, u, v, sizes), a few mm in front of it along `inward`.
void AddPosters(World& w, const Palette& p, std::mt19937_64& rng, const Vector3d& origin, const Vector3d& u,
                const Vector3d& v, double su, double sv, const Vector3d& inward, double per_m2) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int count = static_cast<int>(std::floor(per_m2 * su * sv + uni(rng)));
  for (int i = 0; i < count && !p.posters.empty(); ++i) {
    const double pw = 0.4 + 0.8 * uni(rng), ph = pw * (0.7 + 0.7 * uni(rng));
    if (pw > su - 0.2 || ph > sv - 0.2) continue;
    const double a = 0.1 + (su - pw - 0.2) * uni(rng);
    const double b = std::min(sv - ph - 0.1, 0.6 + (sv - ph - 0.7) * uni(rng));
    const int tex = p.posters[static_cast<size_t>(uni(rng) * p.posters.size()) % p.posters.size()];
    // Texture rows run down and columns to the viewer's right, so text reads correctly from
    // the side `inward` points to (v is the wall's up direction).
    const Vector3d right = v.cross(inward);
    // Each poster 1 mm further out than the previous one: overlapping posters must not z-fight.
    const Vector3d centre = origin + (a + 0.5 * pw) * u + (b + 0.5 * ph) * v + (0.003 + 0.001 * i) * inward;
    w.AddPoster(centre - 0.5 * pw * right + 0.5 * ph * v, right, -v, pw, ph, tex, 0.9 + 0.2 * uni(rng));
  }
}

double PosterDensity(double richness) { return 0.04 + 0.25 * std::clamp(richness, 0.0, 1.0); }

}  // namespace

World MakeRoom(const RoomSpec& r, const TextureStyle& style) {
  World w;
  const Palette p = MakePalette(w, style, 8);
  std::mt19937_64 rng(style.seed * 7919ULL + 1);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const Vector3d d = r.hi - r.lo;
  const double mpt = 4.0 / style.texture_size;  // one texture tile spans 4 m
  w.AddRect(r.lo, kX, kY, d.x(), d.y(), p.floor, mpt * 0.5);
  w.AddRect(r.lo + d.z() * kZ, kX, kY, d.x(), d.y(), p.ceiling, mpt);
  struct WallDef { Vector3d o, u; double su; Vector3d inward; };
  const WallDef walls[4] = {{r.lo, kY, d.y(), kX},
                            {r.lo + d.x() * kX, kY, d.y(), -kX},
                            {r.lo, kX, d.x(), kY},
                            {r.lo + d.y() * kY, kX, d.x(), -kY}};
  const int wall_tex[4] = {p.wall_noise, p.bricks, p.wall_coarse, p.tiles};
  for (int i = 0; i < 4; ++i) {
    const WallDef& wd = walls[i];
    if (r.blank_wall[static_cast<size_t>(i)]) {
      w.AddRect(wd.o, wd.u, kZ, wd.su, d.z(), p.blank, mpt);
      continue;
    }
    w.AddRect(wd.o, wd.u, kZ, wd.su, d.z(), wall_tex[i], mpt * (i == 1 ? 0.5 : 1.0));
    AddPosters(w, p, rng, wd.o, wd.u, kZ, wd.su, d.z(), wd.inward, PosterDensity(style.richness));
  }
  // Clutter: boxes and two-step blocks in the band between the walls and keep_out.
  const int box_tex[4] = {p.concrete, p.wall_coarse, p.tiles, p.bricks};
  int placed = 0;
  for (int attempt = 0; attempt < 200 && placed < r.clutter_boxes; ++attempt) {
    const double sx = 0.3 + 0.7 * uni(rng), sy = 0.3 + 0.7 * uni(rng), sz = 0.3 + 1.0 * uni(rng);
    const Vector3d lo(r.lo.x() + 0.05 + (d.x() - sx - 0.1) * uni(rng), r.lo.y() + 0.05 + (d.y() - sy - 0.1) * uni(rng),
                      r.lo.z());
    const Vector3d hi = lo + Vector3d(sx, sy, sz);
    const bool overlaps = lo.x() < r.keep_out_hi.x() && hi.x() > r.keep_out_lo.x() && lo.y() < r.keep_out_hi.y() &&
                          hi.y() > r.keep_out_lo.y() && lo.z() < r.keep_out_hi.z() && hi.z() > r.keep_out_lo.z();
    if (overlaps) continue;
    const int tex = box_tex[placed % 4];
    w.AddBox(lo, hi, tex, mpt * 0.5, 0.7 + 0.4 * uni(rng));
    if (placed % 3 == 0) {  // a step on top: a second, smaller box
      const Vector3d lo2 = lo + Vector3d(0.1 * sx, 0.1 * sy, sz);
      w.AddBox(lo2, lo2 + Vector3d(0.5 * sx, 0.5 * sy, 0.3), box_tex[(placed + 1) % 4], mpt * 0.5, 0.8);
    }
    ++placed;
  }
  return w;
}

World MakeCorridor(double length, double width, double height, const TextureStyle& style) {
  World w;
  const Palette p = MakePalette(w, style, 6);
  std::mt19937_64 rng(style.seed * 104729ULL + 3);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double mpt = 4.0 / style.texture_size;
  const double hw = 0.5 * width;
  w.AddRect(Vector3d(0, -hw, 0), kX, kY, length, width, p.tiles, mpt * 0.25, 0.9);
  w.AddRect(Vector3d(0, -hw, height), kX, kY, length, width, p.ceiling, mpt);
  w.AddRect(Vector3d(0, -hw, 0), kX, kZ, length, height, p.wall_noise, mpt);
  w.AddRect(Vector3d(0, hw, 0), kX, kZ, length, height, p.wall_noise, mpt, 0.95);
  w.AddRect(Vector3d(0, -hw, 0), kY, kZ, width, height, p.wall_coarse, mpt);
  w.AddRect(Vector3d(length, -hw, 0), kY, kZ, width, height, p.wall_coarse, mpt);
  // Doors (darker panels with a frame), every few metres on alternating sides.
  for (double x = 2.0 + 2.0 * uni(rng); x < length - 2.0; x += 3.0 + 3.0 * uni(rng)) {
    const bool left = uni(rng) < 0.5;
    const double y = left ? hw - 0.004 : -hw + 0.004;
    w.AddRect(Vector3d(x - 0.05, y, 0), kX, kZ, 1.0, 2.15, p.concrete, mpt, 0.35);
    w.AddRect(Vector3d(x, left ? y - 0.002 : y + 0.002, 0), kX, kZ, 0.9, 2.05, p.wall_coarse, mpt * 2.0, 0.6);
  }
  // Ceiling lights.
  for (double x = 1.5; x < length - 1.0; x += 3.0) {
    w.AddRect(Vector3d(x, -0.3, height - 0.003), kX, kY, 1.2, 0.6, p.blank, mpt, 1.6);
  }
  // Sparse posters.
  AddPosters(w, p, rng, Vector3d(0, -hw, 0), kX, kZ, length, height, kY, PosterDensity(style.richness));
  AddPosters(w, p, rng, Vector3d(0, hw, 0), kX, kZ, length, height, -kY, PosterDensity(style.richness));
  return w;
}

World MakeStairwell(double half, double height, const TextureStyle& style) {
  World w;
  const Palette p = MakePalette(w, style, 6);
  std::mt19937_64 rng(style.seed * 15485863ULL + 5);
  const double mpt = 4.0 / style.texture_size;
  const double s = 2.0 * half;
  w.AddRect(Vector3d(-half, -half, 0), kX, kY, s, s, p.concrete, mpt);
  w.AddRect(Vector3d(-half, -half, height), kX, kY, s, s, p.ceiling, mpt);
  const Vector3d o[4] = {Vector3d(-half, -half, 0), Vector3d(half, -half, 0), Vector3d(half, half, 0),
                         Vector3d(-half, half, 0)};
  const Vector3d u[4] = {kX, kY, -kX, -kY};
  for (int i = 0; i < 4; ++i) {
    // Painted concrete blocks (0.4 m x 0.2 m, faint mortar lines) on three walls, smooth
    // plaster on the fourth: low texture, as real stairwells are, but not featureless.
    if (i == 3) {
      w.AddRect(o[i], u[i], kZ, s, height, p.wall_noise, mpt, 0.95);
    } else {
      w.AddRect(o[i], u[i], kZ, s, height, p.bricks, 3.2 / style.texture_size, 0.9 + 0.05 * i);
    }
    const Vector3d inward = kZ.cross(u[i]);
    AddPosters(w, p, rng, o[i], u[i], kZ, s, height, inward, PosterDensity(style.richness));
  }
  // Square spiral of slabs: each side split into steps of step_len, rising step_h.
  const double band = 1.0, step_len = 0.5, step_h = 0.17, thick = 0.15;
  double z = 0.17;
  for (int loop = 0; z < height - 0.5; ++loop) {
    for (int side = 0; side < 4 && z < height - 0.5; ++side) {
      for (double a = 0; a + step_len <= s + 1e-9 && z < height - 0.5; a += step_len, z += step_h) {
        const Vector3d inward = kZ.cross(u[side]);
        const Vector3d c0 = o[side] + a * u[side];
        const Vector3d c1 = c0 + step_len * u[side] + band * inward;
        const Vector3d lo = c0.cwiseMin(c1) + Vector3d(0, 0, z - thick);
        const Vector3d hi = c0.cwiseMax(c1) + Vector3d(0, 0, z);
        w.AddBox(lo, hi, p.concrete, mpt * 0.5, 0.75 + 0.1 * ((loop + side) % 3));
        // The nosing: a thin dark strip along the inner edge, as on real stairs.
        const Vector3d n_lo = (c0 + band * inward - 0.03 * inward).cwiseMin(c1) + Vector3d(0, 0, z + 0.001);
        const Vector3d n_hi = (c0 + band * inward - 0.03 * inward).cwiseMax(c1) + Vector3d(0, 0, z + 0.001);
        w.AddRect(n_lo, kX, kY, std::max(1e-3, n_hi.x() - n_lo.x()), std::max(1e-3, n_hi.y() - n_lo.y()), p.blank,
                  mpt, 0.3);
        // Handrail posts on every other step: thin vertical bars with strong edges.
        const int step_index = static_cast<int>(std::lround(z / step_h));
        if (step_index % 2 == 0) {
          const Vector3d post = c0 + band * inward + 0.25 * u[side] - 0.06 * inward;
          w.AddBox(post + Vector3d(-0.02, -0.02, z), post + Vector3d(0.02, 0.02, z + 0.9), p.blank, mpt, 0.25);
        }
      }
    }
  }
  return w;
}

World MakeCityBlock(double bx, double by, double street, const TextureStyle& style) {
  World w;
  w.sky = 0.95f;
  const Palette p = MakePalette(w, style, 8);
  std::mt19937_64 rng(style.seed * 32452843ULL + 7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double mpt = 4.0 / style.texture_size;
  const double ox = bx + street, oy = by + street;  // inner edge of the outer facades
  const double big = std::max(ox, oy) + 40.0;
  w.AddRect(Vector3d(-big, -big, 0), kX, kY, 2 * big, 2 * big, p.floor, mpt * 0.5, 0.8);
  // Lane markings: dashed white stripes along the centre line of the ring street.
  const double cx = bx + 0.5 * street, cy = by + 0.5 * street;
  for (double x = -cx; x < cx - 1.5; x += 4.0) {
    w.AddRect(Vector3d(x, -cy - 0.06, 0.002), kX, kY, 1.5, 0.12, p.blank, mpt, 1.3);
    w.AddRect(Vector3d(x, cy - 0.06, 0.002), kX, kY, 1.5, 0.12, p.blank, mpt, 1.3);
  }
  for (double y = -cy; y < cy - 1.5; y += 4.0) {
    w.AddRect(Vector3d(-cx - 0.06, y, 0.002), kX, kY, 0.12, 1.5, p.blank, mpt, 1.3);
    w.AddRect(Vector3d(cx - 0.06, y, 0.002), kX, kY, 0.12, 1.5, p.blank, mpt, 1.3);
  }
  const int facade[4] = {p.bricks, p.tiles, p.wall_noise, p.wall_coarse};
  // A row of buildings along a segment [a0, a1] of a line at distance `line` from the origin on
  // axis `axis` (0: facade normal along y, 1: along x), extending away from the street.
  auto row = [&](int axis, double line, double dir, double a0, double a1) {
    for (double a = a0; a < a1 - 1.0;) {
      const double len = std::min(a1 - a, 6.0 + 8.0 * uni(rng));
      const double depth = 4.0 + 6.0 * uni(rng), h = 5.0 + 12.0 * uni(rng);
      Vector3d lo, hi;
      if (axis == 0) {
        lo = Vector3d(a, std::min(line, line + dir * depth), 0);
        hi = Vector3d(a + len, std::max(line, line + dir * depth), h);
      } else {
        lo = Vector3d(std::min(line, line + dir * depth), a, 0);
        hi = Vector3d(std::max(line, line + dir * depth), a + len, h);
      }
      const int tex = facade[static_cast<size_t>(uni(rng) * 4) % 4];
      w.AddBox(lo, hi, tex, mpt * (0.5 + uni(rng)), 0.7 + 0.4 * uni(rng));
      // Posters / shop signs at street level on the facade facing the street.
      const Vector3d u = axis == 0 ? kX : kY;
      const Vector3d origin = axis == 0 ? Vector3d(a, line, 0) : Vector3d(line, a, 0);
      const Vector3d inward = axis == 0 ? Vector3d(0, -dir, 0) : Vector3d(-dir, 0, 0);
      AddPosters(w, p, rng, origin, u, kZ, len, 3.0, inward, 2.0 * PosterDensity(style.richness));
      a += len + (uni(rng) < 0.25 ? 1.0 + 2.0 * uni(rng) : 0.0);  // occasional gaps
    }
  };
  // Inner block facades face outward (dir into the block), outer ones face inward.
  row(0, -by, +1, -bx, bx);
  row(0, by, -1, -bx, bx);
  row(1, -bx, +1, -by, by);
  row(1, bx, -1, -by, by);
  row(0, -oy, -1, -ox, ox);
  row(0, oy, +1, -ox, ox);
  row(1, -ox, -1, -oy, oy);
  row(1, ox, +1, -oy, oy);
  return w;
}

}  // namespace mdevio::sim
