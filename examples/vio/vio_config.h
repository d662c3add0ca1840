// Configuration of the VIO programs: a YAML file with VINS-Mono's keys where VINS-Mono has one
// (docs/configuration.md lists them all), mapped onto the option structs of the frontend, the
// initializer and the estimator. VINS-Mono's and VINS-Fusion's monocular yaml files load
// unchanged: their keys without an effect here are collected in ignored_keys. Values the file
// does not give stay unset (std::nullopt) or at the structs' defaults; the program fills
// calibration from the sequence.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mdevio/backend/estimator_options.h"
#include "mdevio/backend/initializer_options.h"
#include "mdevio/datasets/sequence.h"
#include "mdevio/factors/imu_preintegration.h"
#include "mdevio/frontend/camera_config.h"
#include "mdevio/frontend/klt_tracker_options.h"
#include "variant.h"

namespace mdevio::vio {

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
  std::string folder;            // files: the maps (*.npy, *.png named by timestamp);
                                 // relative: in the sequence, next to the configuration file,
                                 // then the working directory
  std::string kind = "inverse";  // files/onnx: "inverse" (relative) or "metric"
  double png16_scale = 0.001;    // files: 16-bit PNG value = raw * scale
  double max_time_difference_s = 0.001;  // files: stamp match tolerance
  std::string onnx_model;        // onnx: model file (relative: next to the configuration
                                 // file, then the working directory)
  int onnx_input_side = 518;     // onnx: shorter input side, a multiple of 14
};

// IMU noise as the file states it, in one of two conventions (docs/configuration.md):
//  - VINS-Mono's keys acc_n, gyr_n, acc_w, gyr_w keep VINS-Mono's meaning: per-sample standard
//    deviations at the IMU rate (its preintegration adds their squares per IMU step, without dt);
//  - Kalibr's keys accelerometer_noise_density, gyroscope_noise_density,
//    accelerometer_random_walk, gyroscope_random_walk: continuous-time densities, the unit of
//    ImuNoiseParams and of a sequence's sensor.yaml.
// Giving both keys of one quantity is an error.
struct ImuNoiseConfig {
  std::optional<double> acc_n, gyr_n, acc_w, gyr_w;  // VINS-Mono, per sample
  std::optional<double> acc_density, gyr_density;    // Kalibr *_noise_density
  std::optional<double> acc_walk, gyr_walk;          // Kalibr *_random_walk
  bool any_vins() const { return acc_n || gyr_n || acc_w || gyr_w; }
};

// VINS-Mono's per-sample values at IMU sample period dt_s as the continuous densities that give
// ImuPreintegration the covariance VINS-Mono's IntegrationBase computes (docs/configuration.md):
// VINS-Mono feeds each midpoint step two independent half-weighted samples of variance sigma^2,
// i.e. sigma^2 dt^2 / 2 on the velocity, where a density q gives q^2 dt; its bias walk adds
// sigma^2 dt^2 where a density gives q^2 dt.
inline double VinsWhiteNoiseToDensity(double sigma, double dt_s) {
  return sigma * std::sqrt(0.5 * dt_s);
}
inline double VinsRandomWalkToDensity(double sigma, double dt_s) {
  return sigma * std::sqrt(dt_s);
}

// The run's noise densities into *out (acc_n ... gyr_w of ImuNoiseParams): per quantity the
// Kalibr key, else the VINS-Mono key converted at imu_period_s, else the sequence's density.
// Returns one line saying where each value came from. Throws std::runtime_error
// "<file>: key '<key>': ..." when neither the file nor the sequence states a quantity, or when a
// VINS-Mono key needs a conversion and imu_period_s is not > 0.
std::string ResolveImuNoise(const ImuNoiseConfig& noise, const datasets::ImuCalibration& sequence,
                            double imu_period_s, const std::string& file,
                            const std::string& sequence_name, ImuNoiseParams* out);

// VINS-Mono's `freq` (feature_tracker): the frontend tracks every image, and a frame goes on to
// the estimator when round(published / (t - t_start)) <= freq; when that rate is within 1 % of
// freq the count restarts from the frame. The first image only starts the clock, as in
// VINS-Mono; a gap over 1 s or a step back in time restarts it. freq <= 0: every frame.
class PublishRateGate {
 public:
  explicit PublishRateGate(double freq_hz) : freq_hz_(freq_hz) {}
  // Whether the frame at t_ns is published; call once per tracked frame, in time order.
  bool Accept(int64_t t_ns);

 private:
  double freq_hz_;
  bool started_ = false;
  int64_t start_t_ns_ = 0, last_t_ns_ = 0;
  int count_ = 1;  // frames published since start_t_ns_, the one at start_t_ns_ counted
};

struct VioConfig {
  std::optional<CameraConfig> camera;        // image_width/height, projection/distortion
  std::optional<Eigen::Matrix3d> R_i_c;      // extrinsicRotation / body_T_cam0: camera in IMU
  std::optional<Eigen::Vector3d> p_i_c;      // extrinsicTranslation / body_T_cam0
  ImuNoiseConfig noise;
  std::optional<double> freq_hz;  // VINS-Mono freq; unset or 0: every frame to the estimator
  // ROS 1 topics (mdevio_vio --bag, mdevio_node): image_topic (VINS-Fusion: image0_topic) and
  // imu_topic.
  std::optional<std::string> image_topic, imu_topic;
  // Keys of VINS-Mono / VINS-Fusion files that have no effect here (image1_topic, output paths, loop
  // closure, visualization, ...), in file order; the program prints them on one warning line.
  std::vector<std::string> ignored_keys;
  // The depth keys given (depth source, worker, alignment, gate, MDI, r_D, r_O settings), in
  // file order: the program warns when the variant uses no depth, so they would have no effect.
  std::vector<std::string> depth_keys;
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
// header line is skipped. An empty file gives the defaults. VINS-Fusion's cam0_calib names a
// camera file relative to this file's folder; its keys are read as this file's camera keys.
VioConfig LoadVioConfig(const std::string& file);

}  // namespace mdevio::vio
