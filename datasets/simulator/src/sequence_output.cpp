#include "mdevio/simulator/sequence_output.h"

#include <chrono>
#include <fstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "mdevio/datasets/euroc_writer.h"

namespace mdevio::sim {
namespace {

void WriteYaml(const std::string& path, const YAML::Emitter& e) {
  std::ofstream out(path);
  out << "%YAML:1.0\n" << e.c_str() << "\n";
  if (!out) throw std::runtime_error("WriteSimulatedEuroc: cannot write " + path);
}

}  // namespace

OutputStats WriteSimulatedEuroc(SimulatedSequence& seq, const std::string& root, const OutputOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t_begin = Clock::now();
  datasets::EurocWriterOptions wo;
  wo.camera_comment = "MDE-VIO simulator, " + seq.scenario().name + " (undistorted pinhole)";
  wo.imu_comment = "MDE-VIO simulator IMU (EuRoC-like densities)";
  wo.overwrite = o.overwrite;
  datasets::EurocWriter writer(root, seq.camera_calibration(), seq.imu_calibration(), wo);
  OutputStats stats;
  for (const datasets::ImuRecord& r : seq.imu_records()) writer.AddImu(r);
  for (const datasets::GroundTruthRecord& g : seq.ground_truth()) writer.AddGroundTruth(g);
  stats.imu_samples = seq.imu_samples().size();

  const bool networks = o.write_networks && seq.has_networks();
  SimFrame f;
  while (true) {
    if (!seq.Next(&f)) break;
    stats.seconds_render += 1e-3 * f.render_ms;
    stats.seconds_networks += 1e-3 * f.network_ms;
    writer.AddFrame(f.t_ns, f.image);
    if (o.write_depth) writer.AddDepth("depth0", f.t_ns, f.depth_m, datasets::DepthWriteFormat::kNpyFloat32);
    if (networks) {
      writer.AddDepth("depth_stable", f.t_ns, f.stable_inv_depth, datasets::DepthWriteFormat::kNpyFloat32);
      writer.AddDepth("depth_flicker", f.t_ns, f.flicker_inv_depth, datasets::DepthWriteFormat::kNpyFloat32);
    }
    ++stats.frames;
    if (o.progress) o.progress(stats.frames, seq.num_frames());
  }
  writer.Close();

  const std::string mav0 = writer.mav0();
  if (networks) {
    YAML::Emitter e;
    e.SetDoublePrecision(15);
    e << YAML::BeginMap;
    e << YAML::Comment("Simulated depth networks: relative inverse depth (unknown scale and shift), "
                       "float32 .npy per frame. A prediction for the frame at t is usable from t + latency_s.");
    const char* folders[2] = {"depth_stable", "depth_flicker"};
    size_t i = 0;
    for (const NetworkInfo& n : seq.networks()) {
      e << YAML::Key << n.name << YAML::Value << YAML::BeginMap;
      e << YAML::Key << "folder" << YAML::Value << folders[i++ % 2];
      e << YAML::Key << "kind" << YAML::Value << "relative_inverse_depth";
      e << YAML::Key << "latency_s" << YAML::Value << n.latency_s;
      e << YAML::EndMap;
    }
    e << YAML::EndMap;
    WriteYaml(mav0 + "/depth_networks.yaml", e);
  }
  {
    const Scenario& s = seq.scenario();
    YAML::Emitter e;
    e.SetDoublePrecision(15);  // 9.81, not 9.8100000000000005
    e << YAML::BeginMap;
    e << YAML::Key << "sequence" << YAML::Value << s.name;
    e << YAML::Key << "description" << YAML::Value << s.description;
    e << YAML::Key << "seed" << YAML::Value << s.seed;
    e << YAML::Key << "imu_seed" << YAML::Value << s.imu.seed;
    e << YAML::Key << "duration_s" << YAML::Value << s.trajectory->duration_s();
    e << YAML::Key << "frames" << YAML::Value << stats.frames;
    e << YAML::Key << "camera_rate_hz" << YAML::Value << s.camera_rate_hz;
    e << YAML::Key << "gravity_w" << YAML::Value << YAML::Flow << YAML::BeginSeq << s.imu.g_w.x() << s.imu.g_w.y()
      << s.imu.g_w.z() << YAML::EndSeq;
    e << YAML::Key << "exposure_s" << YAML::Value << s.sensor.exposure_s;
    e << YAML::Key << "image_noise_sigma_dn" << YAML::Value << s.sensor.noise_sigma_dn;
    e << YAML::Key << "depth0" << YAML::Value << "ground-truth z-depth in the camera frame [m], 0 = no hit";
    e << YAML::Key << "notes" << YAML::Value
      << "images are rendered undistorted (cam0/sensor.yaml: radial-tangential with zero coefficients); "
         "timestamps are mid-exposure; "
         "IMU frame = body frame; ground truth has one row per IMU sample";
    e << YAML::EndMap;
    WriteYaml(mav0 + "/simulation.yaml", e);
  }
  stats.seconds_total = std::chrono::duration<double>(Clock::now() - t_begin).count();
  return stats;
}

}  // namespace mdevio::sim
