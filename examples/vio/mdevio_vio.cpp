// mdevio_vio: the baseline monocular VIO end to end (KLT frontend + sliding-window smoother).
//
//   mdevio_vio --sim rich_handheld --seed 1 --config config/sim_default.yaml \
//              --out traj.txt --timing timing.txt --gt-out gt.txt
//   mdevio_vio --euroc /data/MH_01_easy --config config/euroc_mono.yaml --out traj.txt
//
// Writes the body-frame trajectory (TUM: t_s x y z qx qy qz qw) for every frame after
// initialization, a per-frame timing file, progress lines, and a final summary.
// Configuration keys follow VINS-Mono's (docs/backend.md); values the file does not give come
// from the sequence's calibration. Unknown keys and invalid values are errors naming the key.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/klt_tracker.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

namespace {

using mdevio::backend::EstimatorOptions;

struct VioConfig {
  std::optional<mdevio::CameraConfig> camera;
  std::optional<Eigen::Matrix3d> R_b_c;
  std::optional<Eigen::Vector3d> p_b_c;
  std::optional<double> acc_n, gyr_n, acc_w, gyr_w;
  EstimatorOptions estimator;
  mdevio::backend::InitializerOptions init;
  mdevio::KltTrackerOptions tracker;
};

[[noreturn]] void ConfigError(const std::string& file, const std::string& key,
                              const std::string& what) {
  throw std::runtime_error(file + ": key '" + key + "': " + what);
}

double Number(const YAML::Node& n, const std::string& file, const std::string& key) {
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) ConfigError(file, key, "must be finite");
    return v;
  } catch (const YAML::Exception&) {
    ConfigError(file, key, "must be a number");
  }
}

double Positive(const YAML::Node& n, const std::string& file, const std::string& key) {
  const double v = Number(n, file, key);
  if (!(v > 0.0)) ConfigError(file, key, "must be > 0 (got " + std::to_string(v) + ")");
  return v;
}

int Integer(const YAML::Node& n, const std::string& file, const std::string& key, int min) {
  const double v = Number(n, file, key);
  if (v != std::floor(v) || v < min)
    ConfigError(file, key, "must be an integer >= " + std::to_string(min));
  return static_cast<int>(v);
}

bool Flag(const YAML::Node& n, const std::string& file, const std::string& key) {
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
  }
  const int v = Integer(n, file, key, 0);
  if (v > 1) ConfigError(file, key, "must be 0/1 or true/false");
  return v == 1;
}

// VINS-Mono writes matrices as OpenCV maps {rows, cols, dt, data}; a plain list works too.
std::vector<double> Matrix(const YAML::Node& n, const std::string& file, const std::string& key,
                           size_t size) {
  const YAML::Node data = n.IsMap() ? n["data"] : n;
  if (!data || !data.IsSequence() || data.size() != size)
    ConfigError(file, key, "must hold " + std::to_string(size) + " numbers (data: [...])");
  std::vector<double> out;
  for (size_t i = 0; i < size; ++i) out.push_back(Number(data[i], file, key + ".data"));
  return out;
}

VioConfig LoadConfig(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot open the configuration file");
  std::stringstream ss;
  std::string line;
  // OpenCV's FileStorage header "%YAML:1.0" is not YAML 1.2; skip it.
  while (std::getline(in, line))
    if (line.rfind("%YAML", 0) != 0) ss << line << "\n";
  YAML::Node root;
  try {
    root = YAML::Load(ss.str());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ": YAML parse error: " + e.what());
  }
  VioConfig c;
  if (!root || root.IsNull()) return c;
  if (!root.IsMap()) throw std::runtime_error(file + ": the configuration must be a YAML map");
  EstimatorOptions& e = c.estimator;
  std::optional<int> width, height;
  std::optional<std::vector<double>> dist, proj;
  std::string model = "radtan";
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (key == "model_type") {
      const std::string m = v.as<std::string>();
      if (m == "PINHOLE" || m == "pinhole" || m == "radtan") model = "radtan";
      else if (m == "KANNALA_BRANDT" || m == "equidistant") model = "equidistant";
      else ConfigError(file, key, "must be PINHOLE or KANNALA_BRANDT (got '" + m + "')");
    } else if (key == "camera_name") {
      // informational only
    } else if (key == "image_width") {
      width = Integer(v, file, key, 1);
    } else if (key == "image_height") {
      height = Integer(v, file, key, 1);
    } else if (key == "distortion_parameters") {
      if (!v.IsMap()) ConfigError(file, key, "must be a map {k1, k2, p1, p2}");
      dist = std::vector<double>{};
      for (const char* k : {"k1", "k2", "p1", "p2"}) {
        if (!v[k]) ConfigError(file, key + "." + k, "missing");
        dist->push_back(Number(v[k], file, key + "." + k));
      }
    } else if (key == "projection_parameters") {
      if (!v.IsMap()) ConfigError(file, key, "must be a map {fx, fy, cx, cy}");
      proj = std::vector<double>{};
      for (const char* k : {"fx", "fy", "cx", "cy"}) {
        if (!v[k]) ConfigError(file, key + "." + k, "missing");
        proj->push_back(Number(v[k], file, key + "." + k));
      }
    } else if (key == "acc_n") {
      c.acc_n = Positive(v, file, key);
    } else if (key == "gyr_n") {
      c.gyr_n = Positive(v, file, key);
    } else if (key == "acc_w") {
      c.acc_w = Positive(v, file, key);
    } else if (key == "gyr_w") {
      c.gyr_w = Positive(v, file, key);
    } else if (key == "g_norm") {
      e.imu.gravity_w = Eigen::Vector3d(0, 0, -Positive(v, file, key));
      c.init.gravity_magnitude = -e.imu.gravity_w.z();
    } else if (key == "extrinsicRotation") {
      const auto m = Matrix(v, file, key, 9);
      Eigen::Matrix3d R;
      R << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
      if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
        ConfigError(file, key, "is not a rotation matrix");
      c.R_b_c = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    } else if (key == "extrinsicTranslation") {
      const auto m = Matrix(v, file, key, 3);
      c.p_b_c = Eigen::Vector3d(m[0], m[1], m[2]);
    } else if (key == "estimate_extrinsic") {
      const int x = Integer(v, file, key, 0);
      if (x > 1) ConfigError(file, key, "2 (calibrate from scratch) is not supported; use 0 or 1");
      e.estimate_extrinsic = x == 1;
    } else if (key == "estimate_td") {
      e.estimate_td = Flag(v, file, key);
      if (e.estimate_td) ConfigError(file, key, "time-offset estimation is not supported; use 0");
    } else if (key == "td") {
      e.td_s = Number(v, file, key);
    } else if (key == "max_cnt") {
      c.tracker.max_features = Integer(v, file, key, 1);
    } else if (key == "min_dist") {
      c.tracker.min_distance_px = Positive(v, file, key);
    } else if (key == "F_threshold") {
      c.tracker.ransac.threshold_px = Positive(v, file, key);
    } else if (key == "equalize") {
      c.tracker.equalize = Flag(v, file, key);
    } else if (key == "keyframe_parallax") {
      e.features.keyframe_parallax_px = Positive(v, file, key);
    } else if (key == "max_solver_time") {
      e.max_solver_time_s = Positive(v, file, key);
    } else if (key == "max_num_iterations") {
      e.max_num_iterations = Integer(v, file, key, 1);
    } else if (key == "window_size") {  // VINS-Mono: compile-time WINDOW_SIZE
      e.window_size = Integer(v, file, key, 2);
    } else if (key == "linear_solver") {
      e.linear_solver = v.as<std::string>();
      if (e.linear_solver != "DENSE_SCHUR" && e.linear_solver != "SPARSE_SCHUR")
        ConfigError(file, key, "must be DENSE_SCHUR or SPARSE_SCHUR");
    } else if (key == "num_threads") {
      e.num_threads = Integer(v, file, key, 1);
    } else if (key == "pixel_sigma") {
      e.pixel_sigma_px = Positive(v, file, key);
    } else if (key == "huber_loss") {
      e.huber_loss_px = Positive(v, file, key);
    } else if (key == "outlier_reprojection_px") {
      e.outlier_reprojection_px = Positive(v, file, key);
    } else if (key == "min_tracked_features") {
      e.min_tracked_features = Integer(v, file, key, 0);
    } else if (key == "init_min_parallax") {
      c.init.min_parallax_px = Positive(v, file, key);
    } else {
      ConfigError(file, key, "unknown key (see docs/backend.md for the list)");
    }
  }
  if (width || height || dist || proj) {
    if (!width || !height || !proj)
      throw std::runtime_error(file + ": give image_width, image_height and projection_parameters "
                               "together (or none, to use the sequence's calibration)");
    mdevio::CameraConfig cam;
    cam.model = model;
    cam.width = *width;
    cam.height = *height;
    cam.fx = (*proj)[0];
    cam.fy = (*proj)[1];
    cam.cx = (*proj)[2];
    cam.cy = (*proj)[3];
    cam.distortion = dist ? *dist : std::vector<double>{0, 0, 0, 0};
    cam.source = file;
    cam.Validate();
    c.camera = cam;
  }
  if (c.R_b_c.has_value() != c.p_b_c.has_value())
    throw std::runtime_error(file + ": give extrinsicRotation and extrinsicTranslation together");
  try {
    c.tracker.Validate();
    c.init.Validate();
  } catch (const std::exception& ex) {
    throw std::runtime_error(file + ": " + ex.what());
  }
  return c;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

void WriteTum(std::ofstream& os, int64_t t_ns, const Eigen::Vector3d& p,
              const Eigen::Quaterniond& q) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.9f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", t_ns * 1e-9, p.x(),
                p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
  os << buf;
}

// What the main loop needs from a sequence, whatever its source.
struct Input {
  std::string name;
  mdevio::datasets::CameraCalibration camera;
  mdevio::datasets::ImuCalibration imu;
  std::vector<mdevio::ImuSample> imu_samples;  // body frame
  std::vector<int64_t> frame_t_ns;
  std::vector<mdevio::datasets::GroundTruthRecord> ground_truth;
  std::function<cv::Mat(size_t)> image;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mdevio_vio: monocular visual-inertial odometry (baseline smoother)"};
  std::string euroc, sim, config_path, out_path = "traj.txt", timing_path, gt_path;
  uint64_t seed = 1;
  double duration_s = 0;
  double progress_every_s = 5.0;
  bool quiet = false;
  auto* src = app.add_option_group("sequence");
  src->add_option("--euroc", euroc, "EuRoC sequence root (folder holding mav0/)");
  src->add_option("--sim", sim, "simulator suite preset (e.g. rich_handheld)");
  src->require_option(1);
  app.add_option("--config", config_path, "YAML configuration (VINS-Mono keys)")->required();
  app.add_option("--out", out_path, "body trajectory, TUM format");
  app.add_option("--timing", timing_path, "per-frame timing file");
  app.add_option("--gt-out", gt_path, "ground truth, TUM format (when the sequence has it)");
  app.add_option("--seed", seed, "simulator seed");
  app.add_option("--duration", duration_s, "simulator duration override, s (0: preset)");
  app.add_option("--progress", progress_every_s, "a progress line every this many sequence s");
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);

  try {
    VioConfig cfg = LoadConfig(config_path);
    Input input;
    std::unique_ptr<mdevio::sim::SimulatedSequence> simseq;
    mdevio::datasets::Sequence dataset;
    if (!sim.empty()) {
      mdevio::sim::SuiteOptions so;
      so.seed = seed;
      so.duration_s = duration_s;
      simseq = std::make_unique<mdevio::sim::SimulatedSequence>(
          mdevio::sim::MakeSuiteScenario(sim, so));
      input.name = sim;
      input.camera = simseq->camera_calibration();
      input.imu = simseq->imu_calibration();
      const Eigen::Matrix3d R_b_i = input.imu.T_b_i.rotation();
      for (const auto& r : simseq->imu_records()) {
        mdevio::ImuSample smp;
        smp.t_ns = r.t_ns;
        smp.acc = R_b_i * r.acc;
        smp.gyr = R_b_i * r.gyr;
        input.imu_samples.push_back(smp);
      }
      for (size_t k = 0; k < simseq->num_frames(); ++k)
        input.frame_t_ns.push_back(simseq->ToNs(simseq->frame_time_s(k)));
      input.ground_truth = simseq->ground_truth();
      auto* s = simseq.get();
      input.image = [s](size_t k) { return s->RenderFrame(k).image; };
    } else {
      dataset = mdevio::datasets::ReadEuroc(euroc);
      input.name = dataset.name;
      input.camera = dataset.camera;
      input.imu = dataset.imu;
      const Eigen::Matrix3d R_b_i = dataset.imu.T_b_i.rotation();
      for (const auto& r : dataset.imu_records) {
        mdevio::ImuSample s;
        s.t_ns = r.t_ns;
        s.acc = R_b_i * r.acc;  // lever arm ignored: EuRoC's body is the IMU
        s.gyr = R_b_i * r.gyr;
        input.imu_samples.push_back(s);
      }
      for (const auto& f : dataset.frames) input.frame_t_ns.push_back(f.t_ns);
      input.ground_truth = dataset.ground_truth;
      const auto* d = &dataset;
      input.image = [d](size_t k) { return mdevio::datasets::LoadFrameImage(*d, k); };
    }

    // Calibration: the configuration overrides the sequence.
    mdevio::CameraConfig cam;
    if (cfg.camera) {
      cam = *cfg.camera;
    } else {
      cam.model = input.camera.distortion_model == "equidistant" ? "equidistant" : "radtan";
      cam.width = input.camera.width;
      cam.height = input.camera.height;
      cam.fx = input.camera.fx;
      cam.fy = input.camera.fy;
      cam.cx = input.camera.cx;
      cam.cy = input.camera.cy;
      cam.distortion = input.camera.distortion;
      if (input.camera.distortion_model == "none" || cam.distortion.empty())
        cam.distortion = {0, 0, 0, 0};
      cam.source = input.name + " calibration";
    }
    EstimatorOptions& eo = cfg.estimator;
    eo.T_b_c = input.camera.T_b_c;
    if (cfg.R_b_c) {
      eo.T_b_c.linear() = *cfg.R_b_c;
      eo.T_b_c.translation() = *cfg.p_b_c;
    }
    eo.imu.acc_n = cfg.acc_n.value_or(input.imu.acc_n);
    eo.imu.gyr_n = cfg.gyr_n.value_or(input.imu.gyr_n);
    eo.imu.acc_w = cfg.acc_w.value_or(input.imu.acc_w);
    eo.imu.gyr_w = cfg.gyr_w.value_or(input.imu.gyr_w);
    eo.Validate();

    std::shared_ptr<const mdevio::CameraModel> camera = mdevio::CreateCameraModel(cam);
    mdevio::KltTracker tracker(cfg.tracker, camera);
    mdevio::backend::SlidingWindowEstimator estimator(eo, cfg.init);

    std::ofstream traj(out_path);
    if (!traj) throw std::runtime_error("cannot write --out " + out_path);
    std::ofstream timing;
    if (!timing_path.empty()) {
      timing.open(timing_path);
      if (!timing) throw std::runtime_error("cannot write --timing " + timing_path);
      timing << "# t_ns frontend_ms solve_ms marginalization_ms backend_ms features iterations\n";
    }
    if (!gt_path.empty()) {
      std::ofstream gt(gt_path);
      if (!gt) throw std::runtime_error("cannot write --gt-out " + gt_path);
      for (const auto& g : input.ground_truth) WriteTum(gt, g.t_ns, g.p_w_b, g.q_w_b);
    }

    const std::clock_t cpu0 = std::clock();
    const auto wall0 = std::chrono::steady_clock::now();
    double image_ms_total = 0, pipeline_cpu_s = 0;
    std::vector<double> backend_ms, frontend_ms;
    size_t imu_next = 0;
    int64_t first_t = input.frame_t_ns.empty() ? 0 : input.frame_t_ns.front();
    int64_t init_t = -1;
    int frames_done = 0, reinit = 0;
    double next_progress_s = progress_every_s;
    const Eigen::Matrix3d R_b_c = eo.T_b_c.rotation();
    Eigen::Matrix3d R_prev_cur_b = Eigen::Matrix3d::Identity();
    const int64_t td_ns = static_cast<int64_t>(std::llround(eo.td_s * 1e9));
    for (size_t k = 0; k < input.frame_t_ns.size(); ++k) {
      const int64_t t_img = input.frame_t_ns[k];
      const int64_t t_imu = t_img + td_ns;
      // Feed IMU through the first sample at or after the frame; integrate the gyro for the
      // tracker's rotation prediction.
      bool covered = false;
      while (imu_next < input.imu_samples.size()) {
        const mdevio::ImuSample& s = input.imu_samples[imu_next];
        if (imu_next > 0 && k > 0) {
          const mdevio::ImuSample& p = input.imu_samples[imu_next - 1];
          if (p.t_ns >= input.frame_t_ns[k - 1] + td_ns) {
            const double dt = (s.t_ns - p.t_ns) * 1e-9;
            R_prev_cur_b = R_prev_cur_b * mdevio::ExpQ(Eigen::Vector3d(0.5 * (s.gyr + p.gyr) * dt)).toRotationMatrix();
          }
        }
        estimator.ProcessImu(s);
        ++imu_next;
        if (s.t_ns >= t_imu) {
          covered = true;
          break;
        }
      }
      if (!covered) break;  // IMU ends before the images do
      const auto t_img0 = std::chrono::steady_clock::now();
      const cv::Mat image = input.image(k);
      image_ms_total +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_img0)
              .count();
      const std::clock_t cpu_frame0 = std::clock();
      const auto t_fe = std::chrono::steady_clock::now();
      const Eigen::Matrix3d R_c = R_b_c.transpose() * R_prev_cur_b * R_b_c;
      const mdevio::FeatureFrame& ff =
          k == 0 ? tracker.TrackFrame(t_img, image) : tracker.TrackFrame(t_img, image, R_c);
      R_prev_cur_b.setIdentity();
      const double fe_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_fe)
              .count();
      const mdevio::backend::EstimatorFrameOutput out = estimator.ProcessFrame(ff);
      pipeline_cpu_s += static_cast<double>(std::clock() - cpu_frame0) / CLOCKS_PER_SEC;
      ++frames_done;
      frontend_ms.push_back(fe_ms);
      if (out.initialized) backend_ms.push_back(out.total_ms);
      if (out.just_initialized && init_t < 0) init_t = t_img;
      if (out.failure) {
        ++reinit;
        std::printf("[%8.2f s] FAILURE: %s -> re-initializing\n", (t_img - first_t) * 1e-9,
                    out.failure_reason.c_str());
      }
      if (out.initialized) WriteTum(traj, out.t_ns, out.state.p_w_b, out.state.q_w_b);
      if (timing)
        timing << t_img << " " << fe_ms << " " << out.solve_ms << " " << out.marginalization_ms
               << " " << out.total_ms << " " << ff.features.size() << " "
               << out.solver_iterations << "\n";
      const double t_rel = (t_img - first_t) * 1e-9;
      if (!quiet && t_rel >= next_progress_s) {
        next_progress_s += progress_every_s;
        std::printf("[%8.2f s] frame %d %s p = (%.2f %.2f %.2f) features %zu backend %.1f ms\n",
                    t_rel, frames_done, out.initialized ? "tracking" : "initializing",
                    out.state.p_w_b.x(), out.state.p_w_b.y(), out.state.p_w_b.z(),
                    ff.features.size(), out.total_ms);
        std::fflush(stdout);
      }
    }
    const double cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    const double seq_s =
        input.frame_t_ns.empty() ? 0 : (input.frame_t_ns.back() - input.frame_t_ns.front()) * 1e-9;
    std::printf("summary: sequence %s, %d frames, %.1f s\n", input.name.c_str(), frames_done,
                seq_s);
    if (init_t >= 0)
      std::printf("  initialized at %.2f s after the first frame\n", (init_t - first_t) * 1e-9);
    else
      std::printf("  never initialized\n");
    std::printf("  re-initializations: %d\n", reinit);
    std::printf("  backend ms per frame: median %.2f, 95%% %.2f (%zu frames)\n",
                Percentile(backend_ms, 0.5), Percentile(backend_ms, 0.95), backend_ms.size());
    std::printf("  frontend ms per frame: median %.2f, 95%% %.2f\n", Percentile(frontend_ms, 0.5),
                Percentile(frontend_ms, 0.95));
    std::printf("  image load/render: %.1f s (excluded below)\n", image_ms_total * 1e-3);
    std::printf("  CPU time %.1f s in total, wall %.1f s; frontend + backend CPU %.1f s = %.2fx the "
                "sequence duration (%.1f s)\n",
                cpu_s, wall_s, pipeline_cpu_s, seq_s > 0 ? pipeline_cpu_s / seq_s : 0.0, seq_s);
    return init_t >= 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mdevio_vio: error: %s\n", e.what());
    return 1;
  }
}
