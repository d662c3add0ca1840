#include "mdevio/simulator/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace mdevio::sim {
namespace {

// A face expressed in the camera frame for one render.
struct CamFace {
  Eigen::Vector3d o, u, v, n;
  double dc = 0;  // plane: n . X = dc
  double uo = 0, vo = 0;
  int index = 0;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // screen bounding box (inclusive)
};

struct Buffers {
  cv::Mat z;    // CV_32F
  cv::Mat id;   // CV_32S, -1 = no hit
  cv::Mat a;    // CV_32F, face coordinate along axis_u [m]
  cv::Mat b;    // CV_32F, face coordinate along axis_v [m]
};

std::vector<CamFace> PrepareFaces(const World& world, const PinholeCamera& cam, const Eigen::Isometry3d& T_w_c,
                                  double near_m) {
  const Eigen::Matrix3d R_c_w = T_w_c.linear().transpose();
  const Eigen::Vector3d p_w_c = T_w_c.translation();
  std::vector<CamFace> out;
  out.reserve(world.faces().size());
  int index = 0;
  for (const Face& f : world.faces()) {
    CamFace c;
    c.index = index++;
    c.o = R_c_w * (f.origin - p_w_c);
    c.u = R_c_w * f.axis_u;
    c.v = R_c_w * f.axis_v;
    c.n = c.u.cross(c.v);
    c.dc = c.n.dot(c.o);
    if (std::abs(c.dc) < 1e-9) continue;  // camera lies in the plane: the face is edge-on
    c.uo = c.u.dot(c.o);
    c.vo = c.v.dot(c.o);
    // Clip the quad against z >= near (Sutherland-Hodgman, one plane) and bound its projection.
    const Eigen::Vector3d q[4] = {c.o, c.o + f.size_u * c.u, c.o + f.size_u * c.u + f.size_v * c.v,
                                  c.o + f.size_v * c.v};
    double xmin = std::numeric_limits<double>::max(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    int kept = 0;
    auto add = [&](const Eigen::Vector3d& p) {
      const double x = cam.fx * p.x() / p.z() + cam.cx;
      const double y = cam.fy * p.y() / p.z() + cam.cy;
      xmin = std::min(xmin, x); xmax = std::max(xmax, x);
      ymin = std::min(ymin, y); ymax = std::max(ymax, y);
      ++kept;
    };
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d& a = q[i];
      const Eigen::Vector3d& b = q[(i + 1) % 4];
      const bool ina = a.z() >= near_m, inb = b.z() >= near_m;
      if (ina) add(a);
      if (ina != inb) add(a + (near_m - a.z()) / (b.z() - a.z()) * (b - a));
    }
    if (kept == 0) continue;
    c.x0 = std::max(0, static_cast<int>(std::floor(xmin)));
    c.x1 = std::min(cam.width - 1, static_cast<int>(std::ceil(xmax)));
    c.y0 = std::max(0, static_cast<int>(std::floor(ymin)));
    c.y1 = std::min(cam.height - 1, static_cast<int>(std::ceil(ymax)));
    if (c.x0 > c.x1 || c.y0 > c.y1) continue;
    out.push_back(c);
  }
  return out;
}

// Nearest face per pixel for rows [row0, row1).
void Raster(const World& world, const PinholeCamera& cam, const std::vector<CamFace>& faces, double near_m,
            int row0, int row1, Buffers& buf, bool with_coords) {
  constexpr double kEdgeEps = 1e-7;  // shared box edges must not leave cracks
  for (const CamFace& c : faces) {
    const Face& f = world.faces()[static_cast<size_t>(c.index)];
    const int ya = std::max(c.y0, row0), yb = std::min(c.y1, row1 - 1);
    for (int y = ya; y <= yb; ++y) {
      const double yn = (y - cam.cy) / cam.fy;
      float* zr = buf.z.ptr<float>(y);
      int* idr = buf.id.ptr<int>(y);
      float* ar = with_coords ? buf.a.ptr<float>(y) : nullptr;
      float* br = with_coords ? buf.b.ptr<float>(y) : nullptr;
      const double base = c.n.y() * yn + c.n.z();
      for (int x = c.x0; x <= c.x1; ++x) {
        const double xn = (x - cam.cx) / cam.fx;
        const double denom = c.n.x() * xn + base;
        if (std::abs(denom) < 1e-12) continue;
        const double t = c.dc / denom;  // ray (xn, yn, 1): t is the depth z
        if (t < near_m || t >= zr[x]) continue;
        const double a = t * (c.u.x() * xn + c.u.y() * yn + c.u.z()) - c.uo;
        if (a < -kEdgeEps || a > f.size_u + kEdgeEps) continue;
        const double b = t * (c.v.x() * xn + c.v.y() * yn + c.v.z()) - c.vo;
        if (b < -kEdgeEps || b > f.size_v + kEdgeEps) continue;
        zr[x] = static_cast<float>(t);
        idr[x] = c.index;
        if (with_coords) {
          ar[x] = static_cast<float>(a);
          br[x] = static_cast<float>(b);
        }
      }
    }
  }
}

void Shade(const World& world, const PinholeCamera& cam, const std::vector<CamFace>& faces, const Buffers& buf,
           int row0, int row1, cv::Mat& radiance) {
  // Face index -> camera-frame data, for the footprint computation.
  std::vector<const CamFace*> by_index(world.faces().size(), nullptr);
  for (const CamFace& c : faces) by_index[static_cast<size_t>(c.index)] = &c;
  const double ifx = 1.0 / cam.fx, ify = 1.0 / cam.fy;
  for (int y = row0; y < row1; ++y) {
    const double yn = (y - cam.cy) * ify;
    const float* zr = buf.z.ptr<float>(y);
    const int* idr = buf.id.ptr<int>(y);
    const float* ar = buf.a.ptr<float>(y);
    const float* br = buf.b.ptr<float>(y);
    float* out = radiance.ptr<float>(y);
    for (int x = 0; x < cam.width; ++x) {
      const int id = idr[x];
      if (id < 0) {
        out[x] = world.sky;
        continue;
      }
      const Face& f = world.faces()[static_cast<size_t>(id)];
      const CamFace& c = *by_index[static_cast<size_t>(id)];
      // Footprint of one pixel on the plane, from dX/dx = (t/fx) (e_x - r n_x / (n.r)) and
      // the same for y, projected on the face axes: the larger extent picks the mip level.
      const double xn = (x - cam.cx) * ifx;
      const double nr = c.n.x() * xn + c.n.y() * yn + c.n.z();
      const double t = zr[x];
      const double ur = c.u.x() * xn + c.u.y() * yn + c.u.z();
      const double vr = c.v.x() * xn + c.v.y() * yn + c.v.z();
      const double kx = t * ifx, ky = t * ify;
      const double gx = c.n.x() / nr, gy = c.n.y() / nr;
      const double du_x = kx * (c.u.x() - ur * gx), du_y = ky * (c.u.y() - ur * gy);
      const double dv_x = kx * (c.v.x() - vr * gx), dv_y = ky * (c.v.y() - vr * gy);
      const double fu = std::max(std::abs(du_x), std::abs(du_y)) * f.texels_per_m_u;
      const double fv = std::max(std::abs(dv_x), std::abs(dv_y)) * f.texels_per_m_v;
      const Texture& tex = world.texture(f.texture);
      out[x] = f.shade * tex.Sample(ar[x] * f.texels_per_m_u, br[x] * f.texels_per_m_v, std::max(fu, fv));
    }
  }
}

template <typename Fn>
void ParallelRows(int rows, int threads, Fn fn) {
  if (threads <= 1) {
    fn(0, rows);
    return;
  }
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) {
    const int r0 = rows * i / threads, r1 = rows * (i + 1) / threads;
    pool.emplace_back([=, &fn] { fn(r0, r1); });
  }
  for (auto& t : pool) t.join();
}

// Buffers are reused per thread (and per use: depth pass vs radiance pass): allocating
// ~20 MB afresh every frame costs more in page faults than the rendering itself.
Buffers& MakeBuffers(const PinholeCamera& cam, bool with_coords) {
  thread_local Buffers cache[2];
  Buffers& b = cache[with_coords ? 1 : 0];
  b.z.create(cam.height, cam.width, CV_32F);
  b.z.setTo(std::numeric_limits<float>::infinity());
  b.id.create(cam.height, cam.width, CV_32S);
  b.id.setTo(-1);
  if (with_coords) {
    // Only read where id >= 0, i.e. after being written: no need to clear.
    b.a.create(cam.height, cam.width, CV_32F);
    b.b.create(cam.height, cam.width, CV_32F);
  }
  return b;
}

}  // namespace

Renderer::Renderer(PinholeCamera camera, RenderOptions options) : camera_(camera), options_(options) {
  if (camera_.width <= 0 || camera_.height <= 0 || !(camera_.fx > 0) || !(camera_.fy > 0)) {
    throw std::invalid_argument("Renderer: camera needs positive width, height, fx and fy");
  }
  if (options_.supersample < 1 || options_.supersample > 4) {
    throw std::invalid_argument("Renderer: supersample must be in [1, 4], got " +
                                std::to_string(options_.supersample));
  }
}

cv::Mat Renderer::RenderDepth(const World& world, const Eigen::Isometry3d& T_w_c) const {
  const std::vector<CamFace> faces = PrepareFaces(world, camera_, T_w_c, options_.near_m);
  Buffers& buf = MakeBuffers(camera_, false);
  ParallelRows(camera_.height, options_.threads,
               [&](int r0, int r1) { Raster(world, camera_, faces, options_.near_m, r0, r1, buf, false); });
  cv::Mat depth = buf.z.clone();
  depth.setTo(0.0f, buf.id < 0);
  return depth;
}

cv::Mat Renderer::RenderRadiance(const World& world, const Eigen::Isometry3d& T_w_c) const {
  // Sub-pixel j of pixel i (j = s i + k) sits at i + (k + 0.5)/s - 0.5, so the fine camera has
  // f' = s f and c' = s (c + 0.5) - 0.5; INTER_AREA then averages each s x s block exactly.
  const int s = options_.supersample;
  PinholeCamera fine = camera_;
  fine.width *= s;
  fine.height *= s;
  fine.fx *= s;
  fine.fy *= s;
  fine.cx = s * (camera_.cx + 0.5) - 0.5;
  fine.cy = s * (camera_.cy + 0.5) - 0.5;
  const std::vector<CamFace> faces = PrepareFaces(world, fine, T_w_c, options_.near_m);
  Buffers& buf = MakeBuffers(fine, true);
  thread_local cv::Mat fine_radiance;
  fine_radiance.create(fine.height, fine.width, CV_32F);
  cv::Mat& radiance = fine_radiance;
  ParallelRows(fine.height, options_.threads, [&](int r0, int r1) {
    Raster(world, fine, faces, options_.near_m, r0, r1, buf, true);
    Shade(world, fine, faces, buf, r0, r1, radiance);
  });
  if (s == 1) return radiance.clone();
  cv::Mat out;
  cv::resize(radiance, out, cv::Size(camera_.width, camera_.height), 0, 0, cv::INTER_AREA);
  return out;
}

RenderResult Renderer::Render(const World& world, const Eigen::Isometry3d& T_w_c) const {
  RenderResult r;
  r.radiance = RenderRadiance(world, T_w_c);
  r.depth_m = RenderDepth(world, T_w_c);
  return r;
}

}  // namespace mdevio::sim
