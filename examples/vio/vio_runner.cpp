// The VIO program end to end (KLT/DIFT frontend, depth worker, sliding-window smoother): what
// mdevio_vio and the per-variant example programs run (vio_runner.h).
//
//   mdevio_vio --sim rich_handheld --seed 1 --config config/sim_default.yaml
//              --out traj.txt --timing timing.txt --gt-out gt.txt   (one command line)
//   mdevio_vio --euroc /data/MH_01_easy --config config/euroc_mono.yaml --out traj.txt
//   mdevio_vio --tartan /data/TartanGround/Env/Data_diff/P0000 --config my.yaml --out traj.txt
//   mdevio_vio --m3ed /data/car_urban_day.h5 --config my.yaml --out traj.txt
//   mdevio_vio --bag V1_01_easy.bag --config euroc_config.yaml --out traj.txt   (ROS 1 bag)
//
// Writes the body-frame trajectory (TUM: t_s x y z qx qy qz qw) for every frame after
// initialization, a per-frame timing file, progress lines, and a final summary.
// Configuration keys follow VINS-Mono's (docs/backend.md); values the file does not give come
// from the sequence's calibration. Unknown keys and invalid values are errors naming the key.
// Depth (docs/depth.md): `--variant` (or the key `variant`) picks the integration variant,
// `--depth-source` (key `depth_source`) the provider; with --sim the simulator's stable network
// is the default source of every variant but the baseline.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/core/utils/filesystem.hpp>

#include "vio_runner.h"

#include "camera_from_calibration.h"
#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/euroc_reader.h"
#include "mdevio/datasets/m3ed_reader.h"
#include "mdevio/datasets/tartanair_reader.h"
#include "mdevio/depth/depth_worker.h"
#include "mdevio/depth/file_depth_provider.h"
#include "mdevio/depth/onnx_depth_provider.h"
#include "mdevio/depth/simulated_depth_provider.h"
#include "mdevio/factors/so3.h"
#include "mdevio/frontend/camera_model.h"
#include "mdevio/frontend/klt_tracker.h"
#include "fault_injection.h"
#include "vio_config.h"
#include "vio_input.h"

namespace {

// Resident set size of this process, MB (Linux /proc; 0 where unavailable): the endurance
// check reads it from the timing file (docs/reliability.md).
double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long long pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0.0;
  static const double page_mb = static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
  return static_cast<double>(pages_resident) * page_mb;
}

double SortedPercentile(std::vector<double> v, double p) {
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

void WriteTum(std::ofstream& os, int64_t t_ns, const Eigen::Isometry3d& T) {
  WriteTum(os, t_ns, T.translation(), Eigen::Quaterniond(T.rotation()));
}

Eigen::Isometry3d PoseOf(const mdevio::ImuState& s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = s.q_w_b.normalized().toRotationMatrix();
  T.translation() = s.p_w_b;
  return T;
}

mdevio::DepthKind KindOf(const std::string& kind) {
  return kind == "metric" ? mdevio::DepthKind::kMetric : mdevio::DepthKind::kInverse;
}

// The provider the configuration asks for; null for "none".
std::unique_ptr<mdevio::depth::DepthProvider> MakeProvider(
    const mdevio::vio::DepthSourceConfig& d, const mdevio::vio::VioInput& input,
    const std::string& sequence_root, uint64_t seed, const std::string& config_path) {
  using namespace mdevio::depth;
  if (d.source == "none") return nullptr;
  // Relative depth paths are also looked up next to the configuration file ("": it is in the
  // working directory).
  const std::string config_dir = std::filesystem::path(config_path).parent_path().string();
  if (d.source == "sim_stable" || d.source == "sim_flicker" || d.source == "sim_oracle") {
    if (!input.depth_gt)
      throw std::runtime_error(config_path + ": key 'depth_source': " + d.source +
                               " needs the simulator's ground-truth depth (--sim); use files "
                               "or onnx for datasets");
    mdevio::sim::DepthNetworkModel model = d.source == "sim_flicker"
                                               ? mdevio::sim::FlickerModel()
                                               : mdevio::sim::StableModel();
    if (d.source == "sim_oracle") {
      // Every error term off: only the per-frame median normalization and the shift remain.
      model.name = "oracle_affine";
      model.distortion_sigma = 0;
      model.edge_dilation_px = 0;
      model.edge_blur_sigma_px = 0;
      model.texture_copy_gain = 0;
      model.gamma_sigma = 0;
      model.pixel_noise_sigma = 0;
      model.log_scale_sigma = 0;
      model.shift_sigma = 0;
    }
    // The frame of a stamp: the stamps are strictly increasing (vio_input.h).
    auto gt = [&input](int64_t t_ns) {
      const auto it = std::lower_bound(input.frame_t_ns.begin(), input.frame_t_ns.end(), t_ns);
      if (it == input.frame_t_ns.end() || *it != t_ns)
        throw std::runtime_error("no simulator frame at t_ns " + std::to_string(t_ns));
      return input.depth_gt(static_cast<size_t>(it - input.frame_t_ns.begin()));
    };
    // A seed of its own per network, so stable and flicker runs of one sequence differ only in
    // the network.
    return std::make_unique<SimulatedDepthProvider>(
        model, seed * 1000 + (d.source == "sim_stable" ? 11 : d.source == "sim_flicker" ? 12 : 13),
        gt);
  }
  if (d.source == "files") {
    if (d.folder.empty())
      throw std::runtime_error(config_path + ": depth_source files needs the key 'depth_folder'");
    FileDepthProviderOptions fo;
    fo.folder = d.folder;
    // A relative folder is looked up in the sequence first (e.g. mav0/depth_stable), then next
    // to the configuration file, then in the working directory.
    if (d.folder[0] != '/') {
      const std::string in_seq = sequence_root.empty() ? "" : sequence_root + "/" + d.folder;
      const std::string in_cfg = config_dir.empty() ? "" : config_dir + "/" + d.folder;
      if (!in_seq.empty() && cv::utils::fs::isDirectory(in_seq)) fo.folder = in_seq;
      else if (!in_cfg.empty() && cv::utils::fs::isDirectory(in_cfg)) fo.folder = in_cfg;
      else if (!cv::utils::fs::isDirectory(d.folder))
        throw std::runtime_error(config_path + ": depth_folder '" + d.folder +
                                 "' is not a folder (looked in " +
                                 (in_seq.empty() ? std::string() : in_seq + ", ") +
                                 (in_cfg.empty() ? std::string() : in_cfg + ", ") +
                                 "and the working directory)");
    }
    // A EuRoC-style sensor folder (data.csv + data/) holds its maps in data/.
    if (cv::utils::fs::isDirectory(fo.folder + "/data")) fo.folder += "/data";
    fo.kind = KindOf(d.kind);
    fo.source.png16_scale = d.png16_scale;
    fo.source.max_time_difference_ns =
        static_cast<int64_t>(std::llround(d.max_time_difference_s * 1e9));
    fo.source.require_every_frame = false;
    fo.image_size = cv::Size(input.camera.width, input.camera.height);
    fo.latency_s = 0.0;
    return std::make_unique<FileDepthProvider>(fo);
  }
  OnnxDepthOptions oo;
  oo.model_path = d.onnx_model;
  if (oo.model_path.empty())
    throw std::runtime_error(config_path + ": depth_source onnx needs the key 'onnx_model'");
  // A relative model path: next to the configuration file first, then the working directory.
  if (oo.model_path[0] != '/' && !config_dir.empty() &&
      cv::utils::fs::exists(config_dir + "/" + oo.model_path))
    oo.model_path = config_dir + "/" + oo.model_path;
  oo.input_side = d.onnx_input_side;
  oo.output_kind = KindOf(d.kind);
  return std::make_unique<OnnxDepthProvider>(oo);
}

}  // namespace

namespace mdevio::vio {

int RunVio(int argc, char** argv, std::optional<Variant> fixed_variant) {
  const std::string program = fixed_variant
                                  ? std::string("mdevio_") + VariantName(*fixed_variant)
                                  : std::string("mdevio_vio");
  CLI::App app{program + ": monocular visual-inertial odometry with learned depth priors" +
               (fixed_variant ? std::string(" (variant ") + VariantName(*fixed_variant) + ")"
                              : std::string())};
  std::string euroc, tartan, m3ed, bag, m3ed_camchain, m3ed_imu_yaml, sim, config_path;
  std::string out_path = "traj.txt", timing_path, gt_path, shared_data = "../shared/data";
  uint64_t seed = 1;
  double duration_s = 0, sim_td_s = 0;
  double progress_every_s = 5.0;
  bool quiet = false;
  std::string variant_name, depth_source;
  std::vector<std::string> fault_args;
  auto* src = app.add_option_group("sequence");
  src->add_option("--euroc", euroc, "EuRoC sequence root (folder holding mav0/)");
  src->add_option("--tartan", tartan, "TartanAir v1 or TartanGround trajectory folder (with imu/)");
  src->add_option("--m3ed", m3ed, "M3ED sequence HDF5 file");
  src->add_option("--sim", sim, "simulator suite preset (e.g. rich_handheld)");
  src->add_option("--bag", bag, "ROS 1 bag (the configuration's image_topic, imu_topic and "
                                "calibration; docs/datasets.md)");
  src->require_option(1);
  app.add_option("--config", config_path, "YAML configuration (VINS-Mono keys)")->required();
  app.add_option("--out", out_path, "body trajectory, TUM format");
  app.add_option("--timing", timing_path, "per-frame timing file");
  app.add_option("--gt-out", gt_path, "ground truth, TUM format (when the sequence has it)");
  app.add_option("--m3ed-camchain", m3ed_camchain, "M3ED: Kalibr camchain-imucam YAML");
  app.add_option("--m3ed-imu-yaml", m3ed_imu_yaml, "M3ED: Kalibr IMU noise YAML");
  app.add_option("--seed", seed, "simulator seed");
  app.add_option("--duration", duration_s, "simulator duration override, s (0: preset)");
  app.add_option("--sim-td", sim_td_s,
                 "simulator: stamp images td seconds early (IMU time = stamp + td), to exercise "
                 "estimate_td");
  app.add_option("--shared-data", shared_data, "folder of the reference data (euroc_mav preset)");
  app.add_option("--progress", progress_every_s, "a progress line every this many sequence s");
  app.add_flag("--quiet", quiet, "no progress lines");
  if (!fixed_variant)
    app.add_option("--variant", variant_name,
                   "integration variant: baseline, mdi, dr_mdi, orc_mdi, dr_orc_mdi, "
                   "inverse_dift, metric_dift (overrides the key 'variant')");
  app.add_option("--depth-source", depth_source,
                 "depth maps: sim_stable, sim_flicker, files, onnx, none (overrides the key "
                 "'depth_source')");
  app.add_option("--fault", fault_args,
                 "inject a fault, NAME[=VALUE] (repeatable): drop_frames=P, imu_gap=T:D, "
                 "acc_bias_step=T:B, black_frame=T, blur=T:D[:L], depth_nan[=P], "
                 "depth_garbage[=P], depth_throw[=P], depth_slow=F (docs/reliability.md)");
  CLI11_PARSE(app, argc, argv);

  try {
    mdevio::vio::VioConfig cfg = mdevio::vio::LoadVioConfig(config_path);
    if (!cfg.ignored_keys.empty()) {
      std::string keys;
      for (const std::string& k : cfg.ignored_keys) keys += (keys.empty() ? "" : ", ") + k;
      std::printf("warning: %s: ignored (no effect in this program; docs/configuration.md): %s\n",
                  config_path.c_str(), keys.c_str());
    }
    if (fixed_variant) cfg.variant = *fixed_variant;
    else if (!variant_name.empty()) cfg.variant = ParseVariant(variant_name);
    ApplyVariant(&cfg);
    if (!depth_source.empty()) {
      if (depth_source != "none" && depth_source != "sim_stable" &&
          depth_source != "sim_flicker" && depth_source != "sim_oracle" &&
          depth_source != "files" && depth_source != "onnx")
        throw std::runtime_error("--depth-source must be sim_stable, sim_flicker, sim_oracle, "
                                 "files, onnx or none (got '" + depth_source + "')");
      cfg.depth.source = depth_source;
    }
    const bool needs_depth = cfg.estimator.depth.any() || cfg.tracker.dift.enabled;
    if (needs_depth && cfg.depth.source == "none") {
      if (sim.empty())
        throw std::runtime_error(std::string("variant ") + VariantName(cfg.variant) +
                                 " needs depth maps: set depth_source (files or onnx)");
      cfg.depth.source = "sim_stable";
    }
    if (!needs_depth && !cfg.depth_keys.empty()) {
      std::string keys;
      for (const std::string& k : cfg.depth_keys) keys += (keys.empty() ? "" : ", ") + k;
      std::printf("warning: %s: variant %s uses no depth maps, so these keys have no effect: %s\n",
                  config_path.c_str(), VariantName(cfg.variant), keys.c_str());
    }
    const mdevio::vio::FaultSpec faults = mdevio::vio::ParseFaults(fault_args);
    mdevio::vio::VioInput input;
    if (!sim.empty()) {
      input = mdevio::vio::InputFromSimulator(sim, seed, duration_s, shared_data);
      if (!std::isfinite(sim_td_s) || std::abs(sim_td_s) > 0.5)
        throw std::runtime_error("--sim-td must be finite and within +-0.5 s");
      const int64_t shift = static_cast<int64_t>(std::llround(sim_td_s * 1e9));
      for (int64_t& t : input.frame_t_ns) t -= shift;
    } else if (!bag.empty()) {
      input = mdevio::vio::InputFromRosbag(bag, cfg, config_path);
    } else if (!euroc.empty()) {
      input = mdevio::vio::InputFromSequence(mdevio::datasets::ReadEuroc(euroc));
    } else if (!tartan.empty()) {
      input = mdevio::vio::InputFromSequence(mdevio::datasets::ReadTartanAir(tartan));
    } else {
      mdevio::datasets::M3edReaderOptions mo;
      mo.camchain_yaml = m3ed_camchain;
      mo.imu_yaml = m3ed_imu_yaml;
      input = mdevio::vio::InputFromSequence(mdevio::datasets::ReadM3ed(m3ed, mo));
    }

    const mdevio::vio::FaultCounts fault_counts = mdevio::vio::ApplyFaults(faults, seed, &input);
    if (faults.any()) std::printf("%s", faults.Describe().c_str());

    // Calibration: the configuration overrides the sequence.
    const mdevio::CameraConfig cam =
        cfg.camera ? *cfg.camera
                   : mdevio::CameraConfigFromCalibration(input.camera, input.name + " calibration");
    mdevio::backend::EstimatorOptions eo = cfg.estimator;
    eo.T_b_c = input.camera.T_b_c;  // camera in the IMU frame (vio_input.h)
    if (cfg.R_i_c) {
      eo.T_b_c.linear() = *cfg.R_i_c;
      eo.T_b_c.translation() = *cfg.p_i_c;
    }
    // IMU noise: the file's keys in their own convention, converted to densities at the
    // stream's sample period; the rest from the sequence's sensor.yaml (densities).
    const double imu_period_s = mdevio::vio::MedianImuPeriod(input.imu_samples);
    const std::string noise_line = mdevio::vio::ResolveImuNoise(
        cfg.noise, input.imu, imu_period_s, config_path, input.name, &eo.imu);
    std::printf("%s\n", noise_line.c_str());
    if (cfg.noise.any_vins() && input.imu.rate_hz > 0 &&
        std::abs(input.imu.rate_hz * imu_period_s - 1.0) > 0.05)
      std::printf("warning: the sequence states rate_hz %g but its IMU samples come every %.6g s; "
                  "VINS-Mono's per-sample noise keys were converted at the samples' period\n",
                  input.imu.rate_hz, imu_period_s);
    eo.Validate();

    // num_threads is the whole pipeline's budget: OpenCV's image work included.
    cv::setNumThreads(eo.num_threads);
    if (eo.realtime)
      std::printf("realtime: 1: each solve is also capped at max_solver_time = %g s of wall "
                  "clock, so results depend on the machine's load\n", eo.max_solver_time_s);
    std::shared_ptr<const mdevio::CameraModel> camera = mdevio::CreateCameraModel(cam);
    const std::string sequence_root = !euroc.empty() ? euroc : !tartan.empty() ? tartan : "";
    std::unique_ptr<mdevio::depth::DepthProvider> provider =
        needs_depth ? mdevio::vio::WithDepthFaults(
                          faults, seed,
                          MakeProvider(cfg.depth, input, sequence_root, seed, config_path))
                    : nullptr;
    std::unique_ptr<mdevio::depth::DepthWorker> worker;
    mdevio::DepthKind map_kind = mdevio::DepthKind::kInverse;
    if (provider) {
      map_kind = cfg.depth.source == "files" || cfg.depth.source == "onnx"
                     ? KindOf(cfg.depth.kind)
                     : mdevio::DepthKind::kInverse;
      mdevio::depth::DepthWorkerOptions wo;
      wo.mode = cfg.depth.mode == "live"   ? mdevio::depth::DepthWorkerMode::kLive
                : cfg.depth.mode == "sync" ? mdevio::depth::DepthWorkerMode::kSynchronous
                                           : mdevio::depth::DepthWorkerMode::kOffline;
      wo.queue_capacity = cfg.depth.queue_capacity;
      wo.latency_s = cfg.depth.latency_s;
      if (wo.latency_s >= 0) wo.latency_s *= faults.depth_slow;  // else the provider's, scaled
      const std::string provider_name = provider->name();
      worker = std::make_unique<mdevio::depth::DepthWorker>(std::move(provider), wo);
      std::printf("variant %s: depth from %s, %s worker, latency %.0f ms%s\n",
                  VariantName(cfg.variant), provider_name.c_str(), cfg.depth.mode.c_str(),
                  worker->latency_ns() * 1e-6,
                  wo.mode == mdevio::depth::DepthWorkerMode::kOffline
                      ? " (simulated in dataset time)"
                      : "");
    }
    cfg.tracker.depth_kind = map_kind;
    mdevio::KltTracker tracker(cfg.tracker, camera);
    mdevio::backend::SlidingWindowEstimator estimator(eo, cfg.init);
    const cv::Size image_size(cam.width, cam.height);
    cv::Mat latest_map;  // the newest map delivered (DIFT tracks the next frame with it)
    int64_t depth_priors_total = 0, ordinal_total = 0, mdi_total = 0, aligned_frames = 0;

    std::ofstream traj(out_path);
    if (!traj) throw std::runtime_error("cannot write --out " + out_path);
    std::ofstream timing;
    if (!timing_path.empty()) {
      timing.open(timing_path);
      if (!timing) throw std::runtime_error("cannot write --timing " + timing_path);
      timing << "# t_ns frontend_ms solve_ms marginalization_ms backend_ms features iterations "
                "status(0 initializing, 1 tracking, 2 failure) td_s behind_camera solve_ok "
                "depth_priors ordinal_priors mdi_initialized alignment_s alignment_t "
                "frames_with_map alignment_correspondences alignment_inliers depth_gated_out rss_mb\n";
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
    const int64_t first_t = input.frame_t_ns.front();
    const int64_t imu_first_t = input.imu_samples.front().t_ns;
    int64_t init_t = -1;
    int frames_done = 0, reinit = 0, bridged = 0, skipped_before_imu = 0, frames_tracked = 0;
    int skipped_unreadable = 0, maps_rejected = 0;
    // VINS-Mono's freq: every image is tracked, frames at about freq Hz reach the estimator.
    mdevio::vio::PublishRateGate gate(cfg.freq_hz.value_or(0.0));
    if (cfg.freq_hz && *cfg.freq_hz > 0)
      std::printf("freq %g: every image is tracked, about %g frames per second go to the "
                  "estimator\n", *cfg.freq_hz, *cfg.freq_hz);
    std::vector<double> scale_jumps;
    std::vector<double> imu_chi2;  // per frame, IMU consistency monitor
    bool imu_ended = false, tracked_any = false;
    double next_progress_s = progress_every_s;
    const Eigen::Matrix3d R_i_c = eo.T_b_c.rotation();
    Eigen::Matrix3d R_prev_cur_i = Eigen::Matrix3d::Identity();
    int64_t t_prev_imu = -1;  // IMU-clock time of the previous tracked frame
    size_t gyro_from = 1;      // first sample that may end after t_prev_imu
    for (size_t k = 0; k < input.frame_t_ns.size(); ++k) {
      const int64_t t_img = input.frame_t_ns[k];
      const int64_t t_imu =
          t_img + static_cast<int64_t>(std::llround(estimator.td_s() * 1e9));
      // Images before the first IMU sample cannot be placed: documented skip.
      if (t_imu < imu_first_t) {
        ++skipped_before_imu;
        continue;
      }
      // Feed IMU through the first sample at or after the frame (plus the largest td change the
      // solve may make); integrate the gyro since the previous frame for the tracker.
      const int64_t t_need = t_imu + static_cast<int64_t>(std::llround(eo.max_abs_td_s * 2e9));
      while (imu_next < input.imu_samples.size() &&
             (imu_next == 0 || input.imu_samples[imu_next - 1].t_ns < t_need)) {
        estimator.ProcessImu(input.imu_samples[imu_next]);
        ++imu_next;
      }
      if (input.imu_samples[imu_next - 1].t_ns < t_imu) {
        imu_ended = true;  // IMU ends before the images do
        break;
      }
      if (t_prev_imu >= 0) {
        // Gyro rotation over [t_prev_imu, t_imu] from the samples in that interval.
        R_prev_cur_i.setIdentity();
        while (gyro_from < imu_next && input.imu_samples[gyro_from].t_ns <= t_prev_imu)
          ++gyro_from;
        for (size_t j = gyro_from; j < imu_next; ++j) {
          const mdevio::ImuSample& p = input.imu_samples[j - 1];
          const mdevio::ImuSample& s = input.imu_samples[j];
          const int64_t a = std::max(p.t_ns, t_prev_imu), b = std::min(s.t_ns, t_imu);
          if (p.t_ns >= t_imu) break;
          if (b <= a) continue;
          R_prev_cur_i = R_prev_cur_i *
                         mdevio::ExpQ(Eigen::Vector3d(0.5 * (s.gyr + p.gyr) * ((b - a) * 1e-9)))
                             .toRotationMatrix();
        }
      }
      const auto t_img0 = std::chrono::steady_clock::now();
      cv::Mat image;
      try {
        image = input.image(k);
      } catch (const mdevio::datasets::DatasetError& e) {
        // One unreadable or mis-sized image must not end a long run: documented skip.
        ++skipped_unreadable;
        std::printf("[%8.2f s] warning: frame skipped: %s\n", (t_img - first_t) * 1e-9, e.what());
        continue;
      }
      if (image.size() != image_size && frames_tracked == 0)
        throw std::runtime_error("the first image is " + std::to_string(image.cols) + "x" +
                                 std::to_string(image.rows) + ", the camera (" +
                                 (cfg.camera ? config_path : input.name + " calibration") +
                                 ") says " + std::to_string(image_size.width) + "x" +
                                 std::to_string(image_size.height));
      if (image.size() != image_size) {
        ++skipped_unreadable;
        std::printf("[%8.2f s] warning: frame skipped: image %dx%d, the camera is %dx%d\n",
                    (t_img - first_t) * 1e-9, image.cols, image.rows, image_size.width,
                    image_size.height);
        continue;
      }
      image_ms_total +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_img0)
              .count();
      const std::clock_t cpu_frame0 = std::clock();
      const bool to_estimator = gate.Accept(t_img);  // freq (VINS-Mono's publish rule)
      if (worker) {
        // The worker sees the frame now; whatever became usable by this frame's time reaches
        // the estimator (offline: in dataset time, so the run repeats). Only frames that go on
        // to the estimator are worth a network run; DIFT tracks with the newest map anyway.
        if (to_estimator) worker->Submit(image, t_img);
        for (mdevio::depth::DepthPrediction& p : worker->TakeReady(t_img)) {
          if (p.map.empty()) continue;  // counted by the worker
          try {
            estimator.AddDepthMap(p.t_ns, p.map, p.kind, image_size);
          } catch (const std::invalid_argument& e) {
            // A malformed map (type, aspect ratio): the frame goes without one, and says so.
            if (++maps_rejected <= 3)
              std::printf("[%8.2f s] warning: depth map rejected: %s\n",
                          (t_img - first_t) * 1e-9, e.what());
            continue;
          }
          latest_map = p.map;
        }
      }
      const auto t_fe = std::chrono::steady_clock::now();
      const Eigen::Matrix3d R_c = R_i_c.transpose() * R_prev_cur_i * R_i_c;
      const cv::Mat dift_map = cfg.tracker.dift.enabled ? latest_map : cv::Mat();
      const mdevio::FeatureFrame& ff = t_prev_imu < 0
                                           ? tracker.TrackFrame(t_img, image, dift_map)
                                           : tracker.TrackFrame(t_img, image, R_c, dift_map);
      t_prev_imu = t_imu;
      const double fe_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_fe)
              .count();
      ++frames_tracked;
      frontend_ms.push_back(fe_ms);
      if (!to_estimator) {
        pipeline_cpu_s += static_cast<double>(std::clock() - cpu_frame0) / CLOCKS_PER_SEC;
        continue;  // tracked only; the next published frame carries the tracks on
      }
      const mdevio::backend::EstimatorFrameOutput out = estimator.ProcessFrame(ff);
      pipeline_cpu_s += static_cast<double>(std::clock() - cpu_frame0) / CLOCKS_PER_SEC;
      ++frames_done;
      if (out.initialized) backend_ms.push_back(out.total_ms);
      depth_priors_total += out.depth_priors;
      ordinal_total += out.ordinal_priors;
      mdi_total += out.mdi_initialized;
      aligned_frames += out.initialized && out.alignment_valid ? 1 : 0;
      if (out.just_initialized && init_t < 0) init_t = t_img;
      if (out.just_initialized && tracked_any) {
        std::printf("[%8.2f s] re-initialized, %s", (t_img - first_t) * 1e-9,
                    out.initialized_from_bridge
                        ? "from the IMU bridge states (previous world frame and scale)"
                    : out.world_bridged ? "in the previous world frame (IMU bridge)"
                                        : "in a NEW world frame (gap longer than max_bridge_s)");
        if (out.reinit_scale_ratio > 0) {
          std::printf(", scale jump x%.3f (new window speed / bridge speed)",
                      out.reinit_scale_ratio);
          scale_jumps.push_back(out.reinit_scale_ratio);
        }
        std::printf("\n");
        bridged += out.world_bridged ? 1 : 0;
      }
      if (out.solve_failed)
        std::printf("[%8.2f s] solve failed (%s): the frame keeps its IMU prediction\n",
                    (t_img - first_t) * 1e-9, out.solve_message.c_str());
      if (out.failure) {
        ++reinit;
        std::printf("[%8.2f s] FAILURE: %s -> re-initializing\n", (t_img - first_t) * 1e-9,
                    out.failure_reason.c_str());
      }
      if (out.imu_chi2_mean > 0.0) imu_chi2.push_back(out.imu_chi2_mean);
      if (out.imu_inconsistent)
        std::printf("[%8.2f s] warning: IMU and vision disagree: IMU residual chi2 %.2f per "
                    "factor, %.0fx this run's level %.3f, for %d frames (a step in a bias?)\n",
                    (t_img - first_t) * 1e-9, out.imu_chi2_mean,
                    out.imu_chi2_mean / out.imu_chi2_reference, out.imu_chi2_reference,
                    eo.imu_inconsistency_frames);
      if (out.initialized) {
        tracked_any = true;
        WriteTum(traj, out.t_ns, PoseOf(out.state) * input.T_i_b);
      }
      if (timing)
        timing << t_img << " " << fe_ms << " " << out.solve_ms << " " << out.marginalization_ms
               << " " << out.total_ms << " " << ff.features.size() << " "
               << out.solver_iterations << " " << (out.failure ? 2 : out.initialized ? 1 : 0)
               << " " << out.td_s << " " << out.features_behind_camera << " "
               << (out.solve_failed ? 0 : 1) << " " << out.depth_priors << " "
               << out.ordinal_priors << " " << out.mdi_initialized << " " << out.alignment_s
               << " " << out.alignment_t << " " << out.window_frames_with_map << " "
               << out.alignment_correspondences << " " << out.alignment_inliers << " "
               << out.depth_gated_out << " " << ResidentMb() << "\n";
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
    const double seq_s = (input.frame_t_ns.back() - input.frame_t_ns.front()) * 1e-9;
    std::printf("summary: sequence %s, %d frames, %.1f s\n", input.name.c_str(), frames_done,
                seq_s);
    if (frames_tracked != frames_done)
      std::printf("  freq %g: %d frames tracked, %d of them to the estimator\n",
                  cfg.freq_hz.value_or(0.0), frames_tracked, frames_done);
    if (faults.any())
      std::printf("  faults injected: %d frames dropped, %d IMU samples removed, %d black and %d "
                  "blurred frames\n", fault_counts.frames_dropped, fault_counts.imu_samples_removed,
                  fault_counts.black_frames, fault_counts.blurred_frames);
    if (skipped_before_imu > 0)
      std::printf("  %d frames before the first IMU sample skipped\n", skipped_before_imu);
    if (skipped_unreadable > 0)
      std::printf("  %d frames skipped: image unreadable or of the wrong size\n",
                  skipped_unreadable);
    if (imu_ended) std::printf("  the IMU ends before the images: stopped there\n");
    if (init_t >= 0)
      std::printf("  initialized at %.2f s after the first frame\n", (init_t - first_t) * 1e-9);
    else
      std::printf("  never initialized\n");
    std::printf("  re-initializations: %d (%d in the previous world frame)\n", reinit, bridged);
    if (!scale_jumps.empty()) {
      double worst = 1.0;
      for (double r : scale_jumps)
        if (std::abs(std::log(r)) > std::abs(std::log(worst))) worst = r;
      std::printf("  scale jump at re-initialization: worst x%.3f over %zu\n", worst,
                  scale_jumps.size());
    }
    if (!imu_chi2.empty()) {
      std::sort(imu_chi2.begin(), imu_chi2.end());
      std::printf("  IMU consistency: residual chi2 per IMU factor median %.3f, 95%% %.3f; %d "
                  "episodes of IMU and vision disagreeing (imu_inconsistency_ratio %g)\n",
                  imu_chi2[imu_chi2.size() / 2], imu_chi2[imu_chi2.size() * 95 / 100],
                  estimator.num_imu_inconsistencies(), eo.imu_inconsistency_ratio);
    }
    const mdevio::backend::ImuInputStats& is = estimator.imu_input_stats();
    if (is.non_finite + is.non_increasing + is.gaps + is.saturated > 0)
      std::printf("  IMU input: %lld samples used; dropped %lld non-finite, %lld not after the "
                  "previous; %lld gaps longer than max_imu_gap_s %.3g s (longest %.3f s); %lld "
                  "saturated (imu_acc_range / imu_gyr_range)\n",
                  static_cast<long long>(is.accepted), static_cast<long long>(is.non_finite),
                  static_cast<long long>(is.non_increasing), static_cast<long long>(is.gaps),
                  eo.max_imu_gap_s, is.longest_gap_s, static_cast<long long>(is.saturated));
    std::printf("  failed solves: %d; features dropped before a solve (at or behind a camera): "
                "%d\n", estimator.num_failed_solves(), estimator.num_features_behind_camera());
    if (eo.estimate_td) std::printf("  time offset td: %.5f s\n", estimator.td_s());
    if (eo.estimate_extrinsic) {
      const Eigen::Isometry3d T = estimator.T_b_c();
      const Eigen::Quaterniond q(T.rotation());
      std::printf("  extrinsic T_i_c: p = (%.4f %.4f %.4f), q = (%.5f %.5f %.5f %.5f)\n",
                  T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(),
                  q.z(), q.w());
    }
    std::printf("  variant %s\n", VariantName(cfg.variant));
    if (worker) {
      worker->Stop();
      const mdevio::depth::DepthWorkerStats ws = worker->stats();
      const mdevio::backend::DepthMapStats& ms = estimator.depth_map_stats();
      std::printf("  depth worker (%s): %lld submitted, %lld dropped (queue), %lld failed, %lld "
                  "empty; compute %.1f ms mean, %.1f ms 95%%; frames with a usable map %.0f%%\n",
                  worker->provider().name().c_str(), static_cast<long long>(ws.submitted),
                  static_cast<long long>(ws.dropped), static_cast<long long>(ws.failed),
                  static_cast<long long>(ws.empty_maps), ws.compute_ms_mean, ws.compute_ms_p95,
                  100.0 * ws.UsableMapShare(frames_done));  // the frames the estimator saw
      std::printf("  depth maps in the estimator: %lld sampled into window frames, %lld too "
                  "late (frame gone), %d rejected (malformed)\n",
                  static_cast<long long>(ms.attached), static_cast<long long>(ms.too_late),
                  maps_rejected);
      const double n = std::max<double>(1.0, static_cast<double>(backend_ms.size()));
      std::printf("  depth priors per tracked frame: r_D %.1f, r_O %.1f; MDI initialized %lld "
                  "features; alignment valid on %.0f%% of tracked frames (s %.4f, t %.4f at "
                  "the end)\n", depth_priors_total / n, ordinal_total / n,
                  static_cast<long long>(mdi_total), 100.0 * aligned_frames / n,
                  estimator.alignment().s(), estimator.alignment().t());
    }
    std::printf("  backend ms per frame: median %.2f, 95%% %.2f (%zu frames)\n",
                SortedPercentile(backend_ms, 0.5), SortedPercentile(backend_ms, 0.95), backend_ms.size());
    std::printf("  frontend ms per frame: median %.2f, 95%% %.2f\n", SortedPercentile(frontend_ms, 0.5),
                SortedPercentile(frontend_ms, 0.95));
    std::printf("  image load/render: %.1f s (excluded below)\n", image_ms_total * 1e-3);
    std::printf("  CPU time %.1f s in total, wall %.1f s; frontend + backend CPU %.1f s = %.2fx the "
                "sequence duration (%.1f s)\n",
                cpu_s, wall_s, pipeline_cpu_s, seq_s > 0 ? pipeline_cpu_s / seq_s : 0.0, seq_s);
    return init_t >= 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.what());
    return 1;
  }
}

}  // namespace mdevio::vio
