#include "mdevio/simulator/world.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mdevio::sim {

int World::AddTexture(Texture texture) {
  textures_.push_back(std::make_shared<const Texture>(std::move(texture)));
  return static_cast<int>(textures_.size()) - 1;
}

void World::AddFace(Face f, double albedo) {
  if (f.texture < 0 || f.texture >= num_textures()) {
    throw std::invalid_argument("World: face refers to texture " + std::to_string(f.texture) + " but only " +
                                std::to_string(num_textures()) + " exist");
  }
  if (!(f.size_u > 0) || !(f.size_v > 0)) throw std::invalid_argument("World: face sizes must be positive");
  f.axis_u.normalize();
  f.axis_v.normalize();
  if (std::abs(f.axis_u.dot(f.axis_v)) > 1e-9) throw std::invalid_argument("World: face axes must be orthogonal");
  const Eigen::Vector3d n = f.axis_u.cross(f.axis_v);
  // Two-sided Lambertian plus ambient: the camera may see a face from either side.
  const double diffuse = std::abs(n.dot(lighting_.light_dir_w));
  f.shade = static_cast<float>(albedo * (lighting_.ambient + (1.0 - lighting_.ambient) * diffuse));
  faces_.push_back(f);
}

void World::AddRect(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis_u, const Eigen::Vector3d& axis_v,
                    double size_u, double size_v, int texture, double metres_per_texel, double albedo) {
  Face f;
  f.origin = origin;
  f.axis_u = axis_u;
  f.axis_v = axis_v;
  f.size_u = size_u;
  f.size_v = size_v;
  f.texture = texture;
  f.texels_per_m_u = f.texels_per_m_v = 1.0 / metres_per_texel;
  AddFace(f, albedo);
}

void World::AddPoster(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis_u, const Eigen::Vector3d& axis_v,
                      double size_u, double size_v, int texture, double albedo) {
  Face f;
  f.origin = origin;
  f.axis_u = axis_u;
  f.axis_v = axis_v;
  f.size_u = size_u;
  f.size_v = size_v;
  f.texture = texture;
  const double n = this->texture(texture).size();
  f.texels_per_m_u = n / size_u;
  f.texels_per_m_v = n / size_v;
  AddFace(f, albedo);
}

void World::AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int texture, double metres_per_texel,
                   double albedo) {
  const Eigen::Vector3d d = hi - lo;
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(), ez = Eigen::Vector3d::UnitZ();
  AddRect(lo, ex, ey, d.x(), d.y(), texture, metres_per_texel, albedo);                            // bottom
  AddRect(lo + d.z() * ez, ex, ey, d.x(), d.y(), texture, metres_per_texel, albedo);               // top
  AddRect(lo, ex, ez, d.x(), d.z(), texture, metres_per_texel, albedo);                            // y = lo
  AddRect(lo + d.y() * ey, ex, ez, d.x(), d.z(), texture, metres_per_texel, albedo);               // y = hi
  AddRect(lo, ey, ez, d.y(), d.z(), texture, metres_per_texel, albedo);                            // x = lo
  AddRect(lo + d.x() * ex, ey, ez, d.y(), d.z(), texture, metres_per_texel, albedo);               // x = hi
}

}  // namespace mdevio::sim
