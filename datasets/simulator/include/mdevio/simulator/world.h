// A static 3D world made of textured rectangles (faces). Boxes, steps and posters are
// built from faces; everything is axis-aligned or at least planar, which keeps ray casting
// exact and cheap. Units: metres, world frame z up.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/simulator/texture.h"

namespace mdevio::sim {

// The rectangle {origin + a * axis_u + b * axis_v : a in [0, size_u], b in [0, size_v]}.
struct Face {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitX();  // unit
  Eigen::Vector3d axis_v = Eigen::Vector3d::UnitY();  // unit, orthogonal to axis_u
  double size_u = 1.0;
  double size_v = 1.0;
  int texture = 0;
  double texels_per_m_u = 256.0;
  double texels_per_m_v = 256.0;
  float shade = 1.0f;  // albedo times lighting, precomputed by World
};

struct LightingOptions {
  Eigen::Vector3d light_dir_w = Eigen::Vector3d(0.3, 0.5, 0.81).normalized();
  double ambient = 0.55;  // fraction of light that does not depend on orientation
};

class World {
 public:
  explicit World(LightingOptions lighting = {}) : lighting_(lighting) {}

  int AddTexture(Texture texture);

  // Adds one face; texel density of a tiling texture is given in metres per texel.
  // albedo scales the texture; orientation-dependent lighting is applied here, so
  // walls meeting at a corner differ in brightness as real ones do.
  void AddRect(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis_u, const Eigen::Vector3d& axis_v,
               double size_u, double size_v, int texture, double metres_per_texel, double albedo = 1.0);

  // A poster: the whole (clamped) texture is stretched over the rectangle.
  void AddPoster(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis_u, const Eigen::Vector3d& axis_v,
                 double size_u, double size_v, int texture, double albedo = 1.0);

  // The six faces of the axis-aligned box [lo, hi], all with one texture.
  void AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int texture, double metres_per_texel,
              double albedo = 1.0);

  const std::vector<Face>& faces() const { return faces_; }
  const Texture& texture(int i) const { return *textures_[static_cast<size_t>(i)]; }
  int num_textures() const { return static_cast<int>(textures_.size()); }

  float sky = 0.9f;  // radiance of rays that hit nothing (open streets)

 private:
  void AddFace(Face f, double albedo);

  LightingOptions lighting_;
  std::vector<std::shared_ptr<const Texture>> textures_;  // shared: worlds are cheap to copy
  std::vector<Face> faces_;
};

}  // namespace mdevio::sim
