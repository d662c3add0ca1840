// Configuration of the VIO programs: a YAML file with VINS-Mono's keys where VINS-Mono has one
// (docs/backend.md lists them all), mapped onto the option structs of the frontend, the
// initializer and the estimator. Values the file does not give stay unset (std::nullopt) or at
// the structs' defaults; the program fills calibration from the sequence.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "mdevio/backend/estimator_options.h"
#include "mdevio/backend/initializer_options.h"
#include "mdevio/frontend/camera_config.h"
#include "mdevio/frontend/klt_tracker_options.h"

namespace mdevio::vio {

// The paper's integration variants (each one switch; docs/depth.md).
enum class Variant { kBaseline, kMdi, kDrMdi, kOrcMdi, kDrOrcMdi, kInverseDift, kMetricDift };
// "baseline", "mdi", "dr_mdi", "orc_mdi", "dr_orc_mdi", "inverse_dift", "metric_dift".
const char* VariantName(Variant v);
// Throws std::invalid_argument listing the names.
Variant ParseVariant(const std::string& name);
// Sets the estimator's depth switches and the tracker's DIFT switch for the variant.
void ApplyVariant(Variant v, backend::EstimatorOptions* e, KltTrackerOptions* t);
struct VioConfig;
// ApplyVariant(c->variant, ...) and then the use_* overrides.
void ApplyVariant(VioConfig* c);

// Where depth maps come from and how the worker runs them (depth_provider.h, depth_worker.h).
struct DepthSourceConfig {
  // "none", "sim_stable", "sim_flicker", "sim_oracle" (simulator input only), "files", "onnx".
  // sim_oracle: the ground truth's inverse depth, normalized per frame by its median and shifted
  // (an affine-invariant network without any error): the upper bound of what priors can give.
  std::string source = "none";
  std::string mode = "offline";  // "offline" (dataset-time latency), "live", "sync"
  double latency_s = -1.0;       // < 0: the provider's (sim 44/12 ms, onnx 44 ms, files 0)
  int queue_capacity = 1;
  std::string folder;            // files: the maps (*.npy, *.png named by timestamp)
  std::string kind = "inverse";  // files/onnx: "inverse" (relative) or "metric"
  double png16_scale = 0.001;    // files: 16-bit PNG value = raw * scale
  double max_time_difference_s = 0.001;  // files: stamp match tolerance
  std::string onnx_model;        // onnx: model file
  int onnx_input_side = 518;     // onnx: shorter input side, a multiple of 14
};

struct VioConfig {
  std::optional<CameraConfig> camera;        // image_width/height, projection/distortion
  std::optional<Eigen::Matrix3d> R_i_c;      // extrinsicRotation: camera in the IMU frame
  std::optional<Eigen::Vector3d> p_i_c;      // extrinsicTranslation
  std::optional<double> acc_n, gyr_n, acc_w, gyr_w;
  backend::EstimatorOptions estimator;
  backend::InitializerOptions init;
  KltTrackerOptions tracker;
  Variant variant = Variant::kBaseline;
  // Ablations: switch one part on or off whatever the variant (keys use_mdi,
  // use_depth_residuals, use_ordinal); applied after the variant.
  std::optional<bool> use_mdi, use_depth_residuals, use_ordinal;
  DepthSourceConfig depth;
};

// Throws std::runtime_error "<file>: key '<key>': <what>" for an unknown key or an invalid
// value, "<file>: ..." for an unreadable file or a YAML syntax error. An OpenCV "%YAML:1.0"
// header line is skipped. An empty file gives the defaults.
VioConfig LoadVioConfig(const std::string& file);

}  // namespace mdevio::vio
