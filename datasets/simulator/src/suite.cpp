#include "mdevio/simulator/suite.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "mdevio/simulator/euroc_trajectory.h"
#include "mdevio/simulator/parametric_trajectory.h"
#include "mdevio/simulator/worlds.h"

namespace mdevio::sim {
namespace {

using Eigen::Vector3d;

// Smooth random handheld motion: a few sinusoids per channel with seeded amplitudes,
// frequencies and phases. amp_scale / freq_scale set how aggressive it is.
void AddRandomSinusoids(Channel& c, std::mt19937_64& rng, int count, double amp, double f_lo, double f_hi) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    Sinusoid s;
    s.amplitude = amp * (0.5 + 0.5 * uni(rng)) / (1.0 + i);
    s.freq_hz = f_lo + (f_hi - f_lo) * uni(rng);
    s.phase_rad = 2.0 * M_PI * uni(rng);
    c.sinusoids.push_back(s);
  }
}

ParametricTrajectoryConfig Handheld(const Vector3d& centre, const Vector3d& amp, double yaw0, double yaw_amp,
                                    double tilt_amp, double f_lo, double f_hi, double duration, uint64_t seed) {
  std::mt19937_64 rng(seed);
  ParametricTrajectoryConfig c;
  c.duration_s = duration;
  Channel* pos[3] = {&c.x, &c.y, &c.z};
  for (int i = 0; i < 3; ++i) {
    pos[i]->offset = centre[i];
    AddRandomSinusoids(*pos[i], rng, 3, amp[i], f_lo, f_hi);
  }
  c.yaw.offset = yaw0;
  AddRandomSinusoids(c.yaw, rng, 3, yaw_amp, 0.5 * f_lo, f_hi);
  AddRandomSinusoids(c.pitch, rng, 2, tilt_amp, f_lo, f_hi);
  AddRandomSinusoids(c.roll, rng, 2, 0.6 * tilt_amp, f_lo, f_hi);
  return c;
}

double SinusoidBound(const Channel& c) {
  double s = 0;
  for (const Sinusoid& q : c.sinusoids) s += std::abs(q.amplitude);
  return s;
}

RoomSpec RoomAround(const ParametricTrajectoryConfig& c, const Vector3d& lo, const Vector3d& hi, double margin) {
  RoomSpec r;
  r.lo = lo;
  r.hi = hi;
  const Vector3d centre(c.x.offset, c.y.offset, c.z.offset);
  const Vector3d half(SinusoidBound(c.x), SinusoidBound(c.y), SinusoidBound(c.z));
  r.keep_out_lo = centre - half - Vector3d::Constant(margin);
  r.keep_out_hi = centre + half + Vector3d::Constant(margin);
  r.keep_out_lo.z() = lo.z() - 1.0;  // clutter below the camera is fine only outside in x/y
  return r;
}

// Control points at dt along a closed rectangle (half sizes hx, hy) at constant speed,
// starting at arc length s0 in the +x direction of the bottom edge.
std::shared_ptr<const UniformBSpline> RingSpline(double hx, double hy, double speed, double s0, double duration,
                                                 double dt, int axis) {
  const double perimeter = 4.0 * (hx + hy);
  auto point = [&](double s) {
    s = std::fmod(std::fmod(s, perimeter) + perimeter, perimeter);
    const double e0 = 2 * hx, e1 = e0 + 2 * hy, e2 = e1 + 2 * hx;
    if (s < e0) return Eigen::Vector2d(-hx + s, -hy);
    if (s < e1) return Eigen::Vector2d(hx, -hy + (s - e0));
    if (s < e2) return Eigen::Vector2d(hx - (s - e1), hy);
    return Eigen::Vector2d(-hx, hy - (s - e2));
  };
  const int degree = 5;
  // Segment i starts at ctrl i; the curve at t is ~ the mean of ctrl[i..i+5], i.e. ctrl at
  // i + 2.5: shift arc length so that the path starts at s0.
  const int n = static_cast<int>(std::ceil(duration / dt)) + degree + 1;
  std::vector<double> ctrl;
  for (int i = 0; i < n; ++i) ctrl.push_back(point(s0 + speed * dt * (i - 2.5))[axis]);
  return std::make_shared<const UniformBSpline>(0.0, dt, degree, ctrl);
}

// Quadruped-like gait on top of a ring path: bobbing ~2 Hz, a few cm; small pitch/roll/yaw sway.
ParametricTrajectoryConfig GroundRobot(double hx, double hy, double speed, double s0, double height,
                                       double duration) {
  ParametricTrajectoryConfig c;
  c.duration_s = duration;
  c.x.spline = RingSpline(hx, hy, speed, s0, duration, 0.5, 0);
  c.y.spline = RingSpline(hx, hy, speed, s0, duration, 0.5, 1);
  c.yaw_from_velocity = true;
  c.z.offset = height;
  c.z.sinusoids = {{0.02, 2.0, 0.0}, {0.005, 4.0, 1.0}};
  c.pitch.sinusoids = {{0.02, 2.0, 0.7}};
  c.roll.sinusoids = {{0.025, 1.0, 0.3}};
  c.yaw.sinusoids = {{0.015, 1.0, 1.9}};
  return c;
}

Scenario Base(const std::string& name, const std::string& description, const SuiteOptions& o) {
  Scenario s;
  s.name = name;
  s.description = description;
  s.seed = o.seed;
  s.imu.seed = o.seed * 31 + 7;
  s.render.threads = std::max(1, o.render_threads);
  return s;
}

double Duration(double preset, const SuiteOptions& o) { return o.duration_s > 0 ? o.duration_s : preset; }

}  // namespace

const std::vector<SuiteEntry>& SuiteEntries() {
  static const std::vector<SuiteEntry> kEntries = {
      {"rich_handheld", 25.0, "baseline: rich texture, handheld 6-DoF motion in a cluttered room"},
      {"lowtex_corridor", 25.0, "nearly uniform walls with sparse posters and doors, walking forward"},
      {"ground_street", 25.0, "quadruped-like robot at 0.5 m, 1 m/s, gait bobbing, a turn, street facades"},
      {"fast_stairwell", 20.0, "fast aggressive rotation (mean ~2, up to ~4 rad/s) climbing a low-texture stairwell"},
      {"long_ground_10hz", 300.0, "5 min, ~300 m loop at 10 Hz, long constant-velocity stretches (weak excitation)"},
      {"blank_walls", 28.0, "three ~5 s stretches facing nearly blank walls from ~1.3 m"},
      {"gentle_start", 25.0, "first ~4 s with very little excitation and parallax, then handheld motion"},
      {"dim_fast_blur", 15.0, "fast shaking (up to ~4 rad/s), 10 ms exposure blur, dim light (gain 0.4), more noise"},
      {"euroc_mav", 60.0, "real MAV motion (EuRoC V1_02_medium ground truth) in a textured room"},
  };
  return kEntries;
}

Scenario MakeSuiteScenario(const std::string& name, const SuiteOptions& o) {
  const SuiteEntry* entry = nullptr;
  for (const SuiteEntry& e : SuiteEntries()) {
    if (e.name == name) entry = &e;
  }
  if (!entry) {
    std::string known;
    for (const SuiteEntry& e : SuiteEntries()) known += " " + e.name;
    throw std::invalid_argument("MakeSuiteScenario: unknown sequence '" + name + "'; known:" + known);
  }
  Scenario s = Base(name, entry->stresses, o);
  const double T = Duration(entry->duration_s, o);
  TextureStyle style;
  style.seed = o.seed;

  if (name == "rich_handheld" || name == "gentle_start" || name == "dim_fast_blur") {
    const bool fast = name == "dim_fast_blur";
    ParametricTrajectoryConfig c =
        Handheld(Vector3d(4, 3, 1.4), Vector3d(1.2, 0.8, 0.3), 0.3, 0.9, 0.15, 0.05, 0.5, T, o.seed + 100);
    if (fast) {
      // On top of the slow walk: fast shaking of the head, ~1-2 Hz, small in position (a few cm)
      // but up to ~4 rad/s in rotation, as a quick handheld pan.
      std::mt19937_64 rng(o.seed + 101);
      for (Channel* ch : {&c.x, &c.y, &c.z}) AddRandomSinusoids(*ch, rng, 2, 0.03, 1.0, 2.0);
      AddRandomSinusoids(c.yaw, rng, 2, 0.3, 0.8, 1.6);
      AddRandomSinusoids(c.pitch, rng, 2, 0.15, 0.8, 1.6);
      AddRandomSinusoids(c.roll, rng, 1, 0.1, 0.8, 1.6);
    }
    if (name == "gentle_start") {
      // Sinusoids start at 3% of their amplitude and ramp up between 4 s and 7 s.
      for (Channel* ch : {&c.x, &c.y, &c.z, &c.yaw, &c.pitch, &c.roll}) ch->envelope = {0.03, 4.0, 7.0};
    }
    style.richness = fast ? 0.7 : 1.0;
    s.world = std::make_shared<World>(MakeRoom(RoomAround(c, Vector3d(0, 0, 0), Vector3d(8, 6, 3), 0.6), style));
    s.trajectory = std::make_shared<ParametricTrajectory>(c);
    if (fast) {
      s.sensor.gain = 0.4;
      s.sensor.noise_sigma_dn = 3.0;
      s.sensor.vignetting = 0.4;
      s.sensor.exposure_s = 0.010;
      s.sensor.blur_subframes = 6;
    }
  } else if (name == "lowtex_corridor") {
    ParametricTrajectoryConfig c;
    c.duration_s = T;
    const double speed = std::min(1.0, 26.0 / T);
    c.x.offset = 1.5;
    c.x.rate = speed;
    c.x.sinusoids = {{0.05, 0.9, 0.0}};
    c.y.sinusoids = {{0.15, 0.25, 0.5}, {0.03, 0.9, 1.0}};
    c.z.offset = 1.5;
    c.z.sinusoids = {{0.03, 1.8, 0.0}, {0.05, 0.2, 2.0}};
    c.yaw.sinusoids = {{0.35, 0.12, 0.3}, {0.05, 0.9, 1.1}};
    c.pitch.sinusoids = {{0.08, 0.3, 0.1}, {0.02, 1.8, 0.4}};
    c.roll.sinusoids = {{0.04, 0.4, 0.8}};
    style.richness = 0.08;
    s.world = std::make_shared<World>(MakeCorridor(1.5 + speed * T + 4.0, 2.2, 2.6, style));
    s.trajectory = std::make_shared<ParametricTrajectory>(c);
  } else if (name == "ground_street" || name == "long_ground_10hz") {
    const bool long_run = name == "long_ground_10hz";
    const double bx = long_run ? 40.0 : 15.0, by = long_run ? 25.0 : 10.0, street = long_run ? 10.0 : 8.0;
    // Drive on the right half of the street, counter-clockwise around the block.
    const double lane = 0.3 * street;
    const double hx = bx + lane, hy = by + lane;
    const double speed = 1.0;
    const double s0 = long_run ? 10.0 : 2.0 * hx - 12.0;  // short run: a turn after ~12 s
    style.richness = 0.8;
    s.world = std::make_shared<World>(MakeCityBlock(bx, by, street, style));
    s.trajectory = std::make_shared<ParametricTrajectory>(GroundRobot(hx, hy, speed, s0, 0.52, T));
    if (long_run) s.camera_rate_hz = 10.0;
  } else if (name == "fast_stairwell") {
    ParametricTrajectoryConfig c;
    c.duration_s = T;
    const double w = 2.0 * M_PI / 12.0;  // one turn of the helix every 12 s
    c.x.sinusoids = {{0.35, w / (2 * M_PI), M_PI / 2}, {0.04, 2.3, 0.0}};
    c.y.sinusoids = {{0.35, w / (2 * M_PI), 0.0}, {0.04, 1.7, 1.0}};
    c.z.offset = 1.3;
    c.z.rate = 0.2;
    c.z.sinusoids = {{0.05, 1.9, 0.5}};
    c.yaw.rate = w;
    c.yaw.offset = M_PI / 2;
    c.yaw.sinusoids = {{0.4, 0.6, 0.0}, {0.12, 1.6, 1.3}};
    c.pitch.offset = 0.1;
    c.pitch.sinusoids = {{0.2, 0.9, 0.4}, {0.06, 2.0, 0.2}};
    c.roll.sinusoids = {{0.15, 1.1, 0.9}};
    style.richness = 0.25;
    s.world = std::make_shared<World>(MakeStairwell(2.0, 1.3 + 0.2 * T + 3.0, style));
    s.trajectory = std::make_shared<ParametricTrajectory>(c);
  } else if (name == "blank_walls") {
    // Key poses (x, y, yaw) held per second; the quintic spline rounds the transitions.
    // Room 6 x 5 x 3; walls x = 0 and y = 5 are nearly blank.
    struct Key { double x, y, yaw; int seconds; };
    const std::vector<Key> keys = {{3.0, 2.2, 0.0, 6},   {3.0, 3.7, M_PI / 2, 6}, {3.0, 2.2, -0.3, 3},
                                   {1.3, 2.5, M_PI, 6}, {3.2, 2.0, 0.2, 3},      {2.5, 3.7, M_PI / 2, 6},
                                   {3.0, 2.5, 0.0, 100}};
    // The curve at t follows control point ~t + 2.5: the first key is held 3 s longer, so the
    // blank-wall stretches are centred near t = 6.5, 15.5 and 24.5 s.
    std::vector<double> cx, cy, cyaw;
    for (const Key& k : keys) {
      for (int i = 0; i < k.seconds; ++i) {
        cx.push_back(k.x);
        cy.push_back(k.y);
        cyaw.push_back(k.yaw);
      }
    }
    const size_t n = static_cast<size_t>(std::ceil(T)) + 6;
    cx.resize(std::max(n, cx.size()), cx.back());
    cy.resize(cx.size(), cy.back());
    cyaw.resize(cx.size(), cyaw.back());
    ParametricTrajectoryConfig c;
    c.duration_s = T;
    c.x.spline = std::make_shared<const UniformBSpline>(0.0, 1.0, 5, cx);
    c.y.spline = std::make_shared<const UniformBSpline>(0.0, 1.0, 5, cy);
    c.yaw.spline = std::make_shared<const UniformBSpline>(0.0, 1.0, 5, cyaw);
    c.x.sinusoids = {{0.05, 0.4, 0.0}, {0.02, 1.1, 1.0}};
    c.y.sinusoids = {{0.05, 0.3, 2.0}, {0.02, 0.9, 0.3}};
    c.z.offset = 1.45;
    c.z.sinusoids = {{0.08, 0.25, 0.0}, {0.02, 1.6, 0.5}};
    c.yaw.sinusoids = {{0.05, 0.35, 0.7}};
    c.pitch.sinusoids = {{0.06, 0.3, 0.2}, {0.02, 1.2, 0.0}};
    c.roll.sinusoids = {{0.04, 0.45, 0.0}};
    RoomSpec r;
    r.lo = Vector3d(0, 0, 0);
    r.hi = Vector3d(6, 5, 3);
    r.keep_out_lo = Vector3d(0.9, 1.5, -1);
    r.keep_out_hi = Vector3d(4.5, 4.4, 4);
    r.clutter_boxes = 4;
    r.blank_wall = {{true, false, false, true}};
    style.richness = 0.9;
    s.world = std::make_shared<World>(MakeRoom(r, style));
    s.trajectory = std::make_shared<ParametricTrajectory>(c);
  } else if (name == "euroc_mav") {
    const std::string path = o.shared_data_dir + "/trajectories/euroc/V1_02_medium.txt";
    EurocTrajectoryOptions eo;
    eo.duration_s = T;
    auto traj = FitEurocTrajectory(path, eo);
    // A room around the flown volume, as the Vicon room is: walls 1.5 m beyond it.
    Vector3d lo = Vector3d::Constant(1e9), hi = Vector3d::Constant(-1e9);
    for (double t = 0; t <= traj->duration_s(); t += 0.05) {
      const Vector3d p = traj->Evaluate(t).p_w_b;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    RoomSpec r;
    r.keep_out_lo = lo - Vector3d::Constant(0.5);
    r.keep_out_hi = hi + Vector3d::Constant(0.5);
    r.lo = lo - Vector3d(2.0, 2.0, 0.0);
    r.lo.z() = std::min(0.0, lo.z() - 0.3);
    r.hi = hi + Vector3d(2.0, 2.0, 1.0);
    r.keep_out_lo.z() = r.lo.z() - 1.0;
    r.clutter_boxes = 14;
    style.richness = 0.9;
    s.world = std::make_shared<World>(MakeRoom(r, style));
    s.trajectory = std::move(traj);
  }
  return s;
}

}  // namespace mdevio::sim
