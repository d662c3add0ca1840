#include "vio_config.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

namespace mdevio::vio {
namespace {

using backend::EstimatorOptions;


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
  // Beyond int the cast is undefined behaviour (fuzz_vio_config).
  if (v > std::numeric_limits<int>::max())
    ConfigError(file, key, "must be at most " + std::to_string(std::numeric_limits<int>::max()));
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

std::string Text(const YAML::Node& n, const std::string& file, const std::string& key) {
  if (!n.IsScalar()) ConfigError(file, key, "must be a string");
  return n.as<std::string>();
}

std::string OneOf(const YAML::Node& n, const std::string& file, const std::string& key,
                  const std::vector<std::string>& allowed) {
  const std::string v = Text(n, file, key);
  std::string list;
  for (const std::string& a : allowed) {
    if (v == a) return v;
    list += (list.empty() ? "" : ", ") + a;
  }
  ConfigError(file, key, "must be one of " + list + " (got '" + v + "')");
}

double NonNegative(const YAML::Node& n, const std::string& file, const std::string& key) {
  const double v = Number(n, file, key);
  if (v < 0.0) ConfigError(file, key, "must be >= 0 (got " + std::to_string(v) + ")");
  return v;
}

// Keys of VINS-Mono's and VINS-Fusion's yaml files that change nothing here: image1_topic, output
// and pose-graph paths, loop closure, visualization, VINS-Fusion's threading and second camera,
// and settings that only matter with a feature this program rejects (rolling_shutter_tr,
// fisheye_mask_path). camera_name is a label.
bool IsIgnoredVinsKey(const std::string& key) {
  static const char* const kIgnored[] = {
      "image1_topic", "output_path",
      "pose_graph_save_path", "loop_closure", "load_previous_pose_graph", "fast_relocalization",
      "save_image", "show_track", "visualize_imu_forward", "visualize_camera_size",
      "multiple_thread", "cam1_calib", "body_T_cam1", "rolling_shutter_tr", "fisheye_mask_path",
      "camera_name"};
  for (const char* k : kIgnored)
    if (key == k) return true;
  return false;
}

// Keys that only act when the variant uses depth maps (docs/configuration.md, "Monocular depth").
bool IsDepthKey(const std::string& key) {
  for (const char* prefix : {"depth_", "onnx_", "alignment_", "ordinal_"})
    if (key.rfind(prefix, 0) == 0) return true;
  for (const char* k : {"variance_gate", "sigma2_thresh", "gate_gamma", "mdi_tau", "mdi_gate",
                        "max_ordinal_pairs", "dift_edge_ratio", "dift_edge_radius"})
    if (key == k) return true;
  return false;
}

// The camera keys as read; interpreted once the whole file (and cam0_calib) is read, because
// projection_parameters means different things for PINHOLE and KANNALA_BRANDT.
struct CameraKeys {
  std::string model = "radtan";
  std::optional<int> width, height;
  std::optional<YAML::Node> dist, proj;
  std::string dist_file, proj_file;  // where each map came from, for errors
  std::string model_file;
};

// Reads `key` into *k when it is a camera key (true), else false.
bool ReadCameraKey(const std::string& key, const YAML::Node& v, const std::string& file,
                   CameraKeys* k) {
  if (key == "model_type") {
    // Case-insensitive, as VINS-Mono's camera factory reads it.
    const std::string given = Text(v, file, key);
    std::string m = given;
    for (char& ch : m) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (m == "pinhole" || m == "radtan") k->model = "radtan";
    else if (m == "kannala_brandt" || m == "equidistant") k->model = "equidistant";
    else if (m == "mei")
      ConfigError(file, key, "MEI (unified omnidirectional) is not supported; calibrate the "
                             "camera as PINHOLE or KANNALA_BRANDT (for VINS-Fusion's EuRoC files "
                             "point cam0_calib at cam0_pinhole.yaml)");
    else ConfigError(file, key, "must be PINHOLE or KANNALA_BRANDT (got '" + given + "')");
    k->model_file = file;
  } else if (key == "image_width") {
    k->width = Integer(v, file, key, 1);
  } else if (key == "image_height") {
    k->height = Integer(v, file, key, 1);
  } else if (key == "distortion_parameters") {
    if (!v.IsMap()) ConfigError(file, key, "must be a map {k1, k2, p1, p2}");
    k->dist = v;
    k->dist_file = file;
  } else if (key == "projection_parameters") {
    if (!v.IsMap()) ConfigError(file, key, "must be a map {fx, fy, cx, cy}");
    k->proj = v;
    k->proj_file = file;
  } else if (key == "mirror_parameters") {
    ConfigError(file, key, "MEI (unified omnidirectional) cameras are not supported");
  } else {
    return false;
  }
  return true;
}

std::vector<double> MapValues(const YAML::Node& v, const std::string& file,
                              const std::string& key, const std::vector<const char*>& names) {
  std::vector<double> out;
  for (const char* n : names) {
    if (!v[n]) ConfigError(file, key + "." + n, "missing");
    out.push_back(Number(v[n], file, key + "." + n));
  }
  return out;
}

// VINS-Fusion's cam0_calib file: camera keys only (a %YAML:1.0 header and '---' allowed).
YAML::Node LoadYamlFile(const std::string& file, const std::string& what) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot open the " + what);
  std::stringstream ss;
  std::string line;
  // OpenCV's FileStorage header "%YAML:1.0" is not YAML 1.2; skip it.
  while (std::getline(in, line))
    if (line.rfind("%YAML", 0) != 0) ss << line << "\n";
  try {
    return YAML::Load(ss.str());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ": YAML parse error: " + e.what());
  }
}

}  // namespace

bool PublishRateGate::Accept(int64_t t_ns) {
  if (!(freq_hz_ > 0.0)) return true;
  // A gap over 1 s or a step back restarts the clock, as VINS-Mono restarts its tracker.
  if (started_ && (t_ns - last_t_ns_ > 1000000000LL || t_ns < last_t_ns_)) {
    started_ = false;
    count_ = 1;
  }
  if (!started_) {
    started_ = true;
    start_t_ns_ = last_t_ns_ = t_ns;
    return false;
  }
  last_t_ns_ = t_ns;
  const double elapsed_s = (t_ns - start_t_ns_) * 1e-9;
  const double rate = elapsed_s > 0.0 ? count_ / elapsed_s : HUGE_VAL;
  if (std::round(rate) > freq_hz_) return false;
  // Close to the target: restart the count here so that the rate follows recent frames.
  if (std::abs(rate - freq_hz_) < 0.01 * freq_hz_) {
    start_t_ns_ = t_ns;
    count_ = 0;
  }
  ++count_;
  return true;
}

std::string ResolveImuNoise(const ImuNoiseConfig& n, const datasets::ImuCalibration& seq,
                            double imu_period_s, const std::string& file,
                            const std::string& sequence_name, ImuNoiseParams* out) {
  if (n.any_vins() && !(imu_period_s > 0.0 && std::isfinite(imu_period_s)))
    ConfigError(file, n.acc_n ? "acc_n" : n.gyr_n ? "gyr_n" : n.acc_w ? "acc_w" : "gyr_w",
                "VINS-Mono's per-sample value needs the IMU rate to become a density, and the "
                "IMU stream has none; give the Kalibr density key instead");
  std::string line;
  auto pick = [&](const std::optional<double>& kalibr, const char* kalibr_key,
                  const std::optional<double>& vins, const char* vins_key, bool walk,
                  double sequence, const char* field) {
    char buf[160];
    double v;
    if (kalibr) {
      v = *kalibr;
      std::snprintf(buf, sizeof(buf), "%s %.4g (%s)", field, v, kalibr_key);
    } else if (vins) {
      v = walk ? VinsRandomWalkToDensity(*vins, imu_period_s)
               : VinsWhiteNoiseToDensity(*vins, imu_period_s);
      std::snprintf(buf, sizeof(buf), "%s %.4g (%s %.4g per sample)", field, v, vins_key, *vins);
    } else {
      v = sequence;
      if (!(v > 0.0))
        ConfigError(file, kalibr_key,
                    "the sequence '" + sequence_name + "' states no IMU noise; give " +
                        kalibr_key + " (density) or " + vins_key +
                        " (VINS-Mono per-sample) in the configuration");
      std::snprintf(buf, sizeof(buf), "%s %.4g (sequence)", field, v);
    }
    line += (line.empty() ? "" : ", ") + std::string(buf);
    return v;
  };
  out->acc_n = pick(n.acc_density, "accelerometer_noise_density", n.acc_n, "acc_n", false,
                    seq.acc_n, "acc_n");
  out->gyr_n = pick(n.gyr_density, "gyroscope_noise_density", n.gyr_n, "gyr_n", false,
                    seq.gyr_n, "gyr_n");
  out->acc_w = pick(n.acc_walk, "accelerometer_random_walk", n.acc_w, "acc_w", true, seq.acc_w,
                    "acc_w");
  out->gyr_w = pick(n.gyr_walk, "gyroscope_random_walk", n.gyr_w, "gyr_w", true, seq.gyr_w,
                    "gyr_w");
  std::string head = "IMU noise densities: ";
  if (n.any_vins()) {
    char buf[120];
    std::snprintf(buf, sizeof(buf), "VINS-Mono keys converted at the IMU period %.6g s "
                  "(white * sqrt(dt/2), walk * sqrt(dt)); ", imu_period_s);
    head += buf;
  }
  return head + line;
}

const char* VariantName(Variant v) {
  switch (v) {
    case Variant::kBaseline: return "baseline";
    case Variant::kMdi: return "mdi";
    case Variant::kDrMdi: return "dr_mdi";
    case Variant::kOrcMdi: return "orc_mdi";
    case Variant::kDrOrcMdi: return "dr_orc_mdi";
    case Variant::kInverseDift: return "inverse_dift";
    case Variant::kMetricDift: return "metric_dift";
  }
  return "?";
}

Variant ParseVariant(const std::string& name) {
  for (Variant v : {Variant::kBaseline, Variant::kMdi, Variant::kDrMdi, Variant::kOrcMdi,
                    Variant::kDrOrcMdi, Variant::kInverseDift, Variant::kMetricDift})
    if (name == VariantName(v)) return v;
  throw std::invalid_argument("unknown variant '" + name + "' (baseline, mdi, dr_mdi, orc_mdi, "
                              "dr_orc_mdi, inverse_dift, metric_dift)");
}

void ApplyVariant(Variant v, backend::EstimatorOptions* e, KltTrackerOptions* t) {
  e->depth.mdi = v == Variant::kMdi || v == Variant::kDrMdi || v == Variant::kOrcMdi ||
                 v == Variant::kDrOrcMdi;
  e->depth.depth_residuals = v == Variant::kDrMdi || v == Variant::kDrOrcMdi;
  e->depth.ordinal = v == Variant::kOrcMdi || v == Variant::kDrOrcMdi;
  t->dift.enabled = v == Variant::kInverseDift || v == Variant::kMetricDift;
  t->dift.variant = v == Variant::kMetricDift ? DiftVariant::kMetric : DiftVariant::kInverse;
}

void ApplyVariant(VioConfig* c) {
  ApplyVariant(c->variant, &c->estimator, &c->tracker);
  if (c->use_mdi) c->estimator.depth.mdi = *c->use_mdi;
  if (c->use_depth_residuals) c->estimator.depth.depth_residuals = *c->use_depth_residuals;
  if (c->use_ordinal) c->estimator.depth.ordinal = *c->use_ordinal;
}

VioConfig LoadVioConfig(const std::string& file) {
  const YAML::Node root = LoadYamlFile(file, "configuration file");
  VioConfig c;
  if (!root || root.IsNull()) return c;
  if (!root.IsMap()) throw std::runtime_error(file + ": the configuration must be a YAML map");
  EstimatorOptions& e = c.estimator;
  CameraKeys cam_keys;
  std::optional<std::string> cam0_calib;
  bool body_T_cam0 = false, extrinsic_rt = false;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    // depth_source: none says what the baseline does anyway: nothing to warn about.
    const bool says_none = key == "depth_source" && v.IsScalar() && v.Scalar() == "none";
    if (IsDepthKey(key) && !says_none) c.depth_keys.push_back(key);
    if (IsIgnoredVinsKey(key)) {
      c.ignored_keys.push_back(key);
    } else if (ReadCameraKey(key, v, file, &cam_keys)) {
      // camera: interpreted below
    } else if (key == "cam0_calib") {  // VINS-Fusion: the camera in a file of its own
      cam0_calib = Text(v, file, key);
    } else if (key == "body_T_cam0") {  // VINS-Fusion: camera in the IMU ("body") frame, 4x4
      const auto m = Matrix(v, file, key, 16);
      Eigen::Matrix4d T;
      for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = m[i];
      const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
      if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
        ConfigError(file, key, "the last row must be [0, 0, 0, 1]");
      if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
        ConfigError(file, key, "is not a rigid transform (rotation block)");
      c.R_i_c = Eigen::Quaterniond(R).normalized().toRotationMatrix();
      c.p_i_c = T.topRightCorner<3, 1>();
      body_T_cam0 = true;
    } else if (key == "imu") {  // VINS-Fusion: 0 runs without IMU
      if (!Flag(v, file, key)) ConfigError(file, key, "0 (no IMU) is not supported: this is a "
                                                      "visual-inertial program; use 1");
    } else if (key == "num_of_cam") {  // VINS-Fusion: 2 is stereo
      if (Integer(v, file, key, 1) != 1)
        ConfigError(file, key, "only 1 (monocular) is supported");
    } else if (key == "fisheye") {  // VINS-Mono: a circular mask image for fisheye lenses
      if (Flag(v, file, key))
        ConfigError(file, key, "1 (fisheye mask) is not supported; use 0");
    } else if (key == "rolling_shutter") {
      if (Flag(v, file, key))
        ConfigError(file, key, "1 (rolling-shutter model) is not supported; use 0");
    } else if (key == "flow_back") {  // VINS-Fusion's forward-backward flow check
      c.tracker.backward_check = Flag(v, file, key);
    } else if (key == "freq") {
      c.freq_hz = NonNegative(v, file, key);
    } else if (key == "image_topic" || key == "image0_topic" || key == "imu_topic") {
      std::optional<std::string>& topic = key == "imu_topic" ? c.imu_topic : c.image_topic;
      if (topic) ConfigError(file, key, "the topic is given twice (image_topic, image0_topic)");
      topic = Text(v, file, key);
      if (topic->empty()) ConfigError(file, key, "must not be empty");
    } else if (key == "acc_n") {  // VINS-Mono: per-sample standard deviations (vio_config.h)
      c.noise.acc_n = Positive(v, file, key);
    } else if (key == "gyr_n") {
      c.noise.gyr_n = Positive(v, file, key);
    } else if (key == "acc_w") {
      c.noise.acc_w = Positive(v, file, key);
    } else if (key == "gyr_w") {
      c.noise.gyr_w = Positive(v, file, key);
    } else if (key == "accelerometer_noise_density") {  // Kalibr: continuous densities
      c.noise.acc_density = Positive(v, file, key);
    } else if (key == "gyroscope_noise_density") {
      c.noise.gyr_density = Positive(v, file, key);
    } else if (key == "accelerometer_random_walk") {
      c.noise.acc_walk = Positive(v, file, key);
    } else if (key == "gyroscope_random_walk") {
      c.noise.gyr_walk = Positive(v, file, key);
    } else if (key == "g_norm") {
      e.imu.gravity_w = Eigen::Vector3d(0, 0, -Positive(v, file, key));
      c.init.gravity_magnitude = -e.imu.gravity_w.z();
    } else if (key == "extrinsicRotation") {
      const auto m = Matrix(v, file, key, 9);
      Eigen::Matrix3d R;
      R << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
      if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
        ConfigError(file, key, "is not a rotation matrix");
      c.R_i_c = Eigen::Quaterniond(R).normalized().toRotationMatrix();
      extrinsic_rt = true;
    } else if (key == "extrinsicTranslation") {
      const auto m = Matrix(v, file, key, 3);
      c.p_i_c = Eigen::Vector3d(m[0], m[1], m[2]);
      extrinsic_rt = true;
    } else if (key == "estimate_extrinsic") {
      const int x = Integer(v, file, key, 0);
      if (x > 1) ConfigError(file, key, "2 (calibrate from scratch) is not supported; use 0 or 1");
      e.estimate_extrinsic = x == 1;
    } else if (key == "extrinsic_prior_sigma_m") {
      e.extrinsic_prior_sigma_m = Positive(v, file, key);
    } else if (key == "extrinsic_prior_sigma_deg") {
      e.extrinsic_prior_sigma_deg = Positive(v, file, key);
    } else if (key == "estimate_td") {
      e.estimate_td = Flag(v, file, key);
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
    } else if (key == "dift_edge_ratio") {
      c.tracker.occlusion_edges.ratio = NonNegative(v, file, key);
      if (c.tracker.occlusion_edges.ratio > 10.0) ConfigError(file, key, "must be in [0, 10]");
    } else if (key == "dift_edge_radius") {
      c.tracker.occlusion_edges.radius_px = Integer(v, file, key, 1);
      if (c.tracker.occlusion_edges.radius_px > 20) ConfigError(file, key, "must be in [1, 20] px");
    } else if (key == "keyframe_parallax") {
      e.features.keyframe_parallax_px = Positive(v, file, key);
    } else if (key == "min_triangulation_angle") {
      e.features.min_triangulation_angle_deg = NonNegative(v, file, key);
    } else if (key == "realtime") {
      e.realtime = Flag(v, file, key);
    } else if (key == "max_solver_time") {
      e.max_solver_time_s = Positive(v, file, key);
    } else if (key == "max_num_iterations") {
      e.max_num_iterations = Integer(v, file, key, 1);
    } else if (key == "window_size") {  // VINS-Mono: compile-time WINDOW_SIZE
      e.window_size = Integer(v, file, key, 2);
    } else if (key == "linear_solver") {
      e.linear_solver = Text(v, file, key);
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
    } else if (key == "min_features_for_outlier_check") {
      e.min_features_for_outlier_check = Integer(v, file, key, 1);
    } else if (key == "max_abs_td") {
      e.max_abs_td_s = Positive(v, file, key);
    } else if (key == "max_imu_gap_s") {
      e.max_imu_gap_s = Positive(v, file, key);
    } else if (key == "imu_inconsistency_ratio") {
      e.imu_inconsistency_ratio = NonNegative(v, file, key);
    } else if (key == "imu_inconsistency_frames") {
      e.imu_inconsistency_frames = Integer(v, file, key, 1);
    } else if (key == "imu_gap_weight") {
      e.imu_gap_weight = Positive(v, file, key);
      if (e.imu_gap_weight > 1.0) ConfigError(file, key, "must be in (0, 1]");
    } else if (key == "imu_acc_range") {
      e.acc_range_mps2 = NonNegative(v, file, key);
    } else if (key == "imu_gyr_range") {
      e.gyr_range_radps = NonNegative(v, file, key);
    } else if (key == "max_bridge_s") {
      e.max_bridge_s = Number(v, file, key);
      if (e.max_bridge_s < 0) ConfigError(file, key, "must be >= 0 (0: never bridge)");
    } else if (key == "reinit_from_bridge") {
      e.reinit_from_bridge = Flag(v, file, key);
    } else if (key == "bridge_velocity_sigma") {
      e.bridge_velocity_sigma_mps = Positive(v, file, key);
    } else if (key == "bridge_velocity_sigma_growth") {
      e.bridge_velocity_sigma_growth = Number(v, file, key);
      if (e.bridge_velocity_sigma_growth < 0) ConfigError(file, key, "must be >= 0");
    } else if (key == "init_min_parallax") {
      c.init.min_parallax_px = Positive(v, file, key);
    // --- monocular depth (docs/depth.md) ---
    } else if (key == "variant") {
      try {
        c.variant = ParseVariant(Text(v, file, key));
      } catch (const std::invalid_argument& ex) {
        ConfigError(file, key, ex.what());
      }
    } else if (key == "use_mdi") {
      c.use_mdi = Flag(v, file, key);
    } else if (key == "use_depth_residuals") {
      c.use_depth_residuals = Flag(v, file, key);
    } else if (key == "use_ordinal") {
      c.use_ordinal = Flag(v, file, key);
    } else if (key == "depth_source") {
      c.depth.source =
          OneOf(v, file, key, {"none", "sim_stable", "sim_flicker", "sim_oracle", "files", "onnx"});
    } else if (key == "depth_mode") {
      c.depth.mode = OneOf(v, file, key, {"offline", "live", "sync"});
    } else if (key == "depth_latency") {
      c.depth.latency_s = NonNegative(v, file, key);
    } else if (key == "depth_queue") {
      c.depth.queue_capacity = Integer(v, file, key, 1);
    } else if (key == "depth_folder") {
      c.depth.folder = Text(v, file, key);
    } else if (key == "depth_kind") {
      c.depth.kind = OneOf(v, file, key, {"inverse", "metric"});
    } else if (key == "depth_png16_scale") {
      c.depth.png16_scale = Positive(v, file, key);
    } else if (key == "depth_max_time_difference") {
      c.depth.max_time_difference_s = Positive(v, file, key);
    } else if (key == "onnx_model") {
      c.depth.onnx_model = Text(v, file, key);
    } else if (key == "onnx_input_side") {
      c.depth.onnx_input_side = Integer(v, file, key, 14);
      if (c.depth.onnx_input_side % 14 != 0) ConfigError(file, key, "must be a multiple of 14");
    } else if (key == "depth_weight") {  // w_D
      e.depth.w_D = NonNegative(v, file, key);
    } else if (key == "depth_huber") {
      e.depth.depth_huber = NonNegative(v, file, key);
    } else if (key == "depth_geometric_check") {
      e.depth.geometric_check = Flag(v, file, key);
    } else if (key == "depth_complement_geometry") {
      e.depth.complement_geometry = Flag(v, file, key);
    } else if (key == "ordinal_weight") {  // w_O
      e.depth.w_O = NonNegative(v, file, key);
    } else if (key == "variance_gate") {
      e.depth.gate = Flag(v, file, key);
    } else if (key == "sigma2_thresh") {
      e.depth.sigma2_thresh = NonNegative(v, file, key);
    } else if (key == "gate_gamma") {
      e.depth.gamma = NonNegative(v, file, key);
    } else if (key == "mdi_tau") {
      e.depth.tau_px = Positive(v, file, key);
    } else if (key == "mdi_gate") {
      e.depth.mdi_gate = Flag(v, file, key);
    } else if (key == "ordinal_tau_dist") {
      e.depth.tau_dist_px = Positive(v, file, key);
    } else if (key == "ordinal_eta") {
      e.depth.eta = NonNegative(v, file, key);
    } else if (key == "ordinal_eps_ratio") {
      e.depth.eps_ratio = NonNegative(v, file, key);
    } else if (key == "max_ordinal_pairs") {
      e.depth.max_ordinal_pairs = Integer(v, file, key, 0);
    } else if (key == "alignment_per_frame") {
      e.depth.alignment.per_frame = Flag(v, file, key);
    } else if (key == "alignment_alpha") {
      e.depth.alignment.alpha = Positive(v, file, key);
      if (e.depth.alignment.alpha > 1.0) ConfigError(file, key, "must be in (0, 1]");
    } else if (key == "alignment_min_rank_correlation_z") {
      e.depth.alignment.min_rank_correlation_z = Number(v, file, key);
    } else if (key == "alignment_inlier_ratio") {
      e.depth.alignment.inlier_ratio = Positive(v, file, key);
      if (e.depth.alignment.inlier_ratio >= 1.0) ConfigError(file, key, "must be in (0, 1)");
    } else if (key == "alignment_min_ray_angle") {
      e.depth.alignment.min_ray_angle_deg = NonNegative(v, file, key);
      if (e.depth.alignment.min_ray_angle_deg >= 90.0) ConfigError(file, key, "must be in [0, 90) deg");
    } else if (key == "alignment_min_correspondences") {
      e.depth.alignment.min_correspondences = Integer(v, file, key, 3);
    } else {
      ConfigError(file, key, "unknown key (see docs/configuration.md for the list)");
    }
  }
  if (body_T_cam0 && extrinsic_rt)
    ConfigError(file, "body_T_cam0",
                "the extrinsic is also given as extrinsicRotation/extrinsicTranslation; give one");
  for (const auto& [vins, kalibr, a, b] :
       {std::tuple{"acc_n", "accelerometer_noise_density", c.noise.acc_n, c.noise.acc_density},
        std::tuple{"gyr_n", "gyroscope_noise_density", c.noise.gyr_n, c.noise.gyr_density},
        std::tuple{"acc_w", "accelerometer_random_walk", c.noise.acc_w, c.noise.acc_walk},
        std::tuple{"gyr_w", "gyroscope_random_walk", c.noise.gyr_w, c.noise.gyr_walk}})
    if (a && b)
      ConfigError(file, vins,
                  std::string("the same noise is also given as '") + kalibr +
                      "': give either the VINS-Mono per-sample value or the Kalibr density");
  // The main file's image size, checked against cam0_calib's (VINS-Fusion states both).
  const std::optional<int> main_width = cam_keys.width, main_height = cam_keys.height;
  std::string cam_file = file;
  if (cam0_calib) {
    if (cam_keys.proj || cam_keys.dist || !cam_keys.model_file.empty())
      ConfigError(file, "cam0_calib", "the camera is also given in this file; give it once");
    // Relative to this file's folder, as VINS-Fusion resolves it.
    cam_file = (*cam0_calib)[0] == '/' || file.find('/') == std::string::npos
                   ? *cam0_calib
                   : file.substr(0, file.find_last_of('/') + 1) + *cam0_calib;
    const YAML::Node cn = LoadYamlFile(cam_file, "camera file (cam0_calib in " + file + ")");
    if (!cn.IsMap()) throw std::runtime_error(cam_file + ": the camera file must be a YAML map");
    cam_keys.width.reset();
    cam_keys.height.reset();
    for (const auto& kv : cn) {
      const std::string key = kv.first.as<std::string>();
      if (key == "camera_name") continue;  // a label
      if (!ReadCameraKey(key, kv.second, cam_file, &cam_keys))
        ConfigError(cam_file, key, "unknown key in a camera file (model_type, image_width, "
                                   "image_height, distortion_parameters, projection_parameters)");
    }
    if (!cam_keys.width || !cam_keys.height || !cam_keys.proj)
      throw std::runtime_error(cam_file + ": give image_width, image_height and "
                               "projection_parameters (cam0_calib of " + file + ")");
    if ((main_width && *main_width != *cam_keys.width) ||
        (main_height && *main_height != *cam_keys.height))
      ConfigError(file, "image_width", "differs from cam0_calib " + cam_file + " (" +
                                           std::to_string(*cam_keys.width) + "x" +
                                           std::to_string(*cam_keys.height) + ")");
  }
  if (cam_keys.width || cam_keys.height || cam_keys.dist || cam_keys.proj) {
    auto together = [&] {
      throw std::runtime_error(file + ": give image_width, image_height and projection_parameters "
                               "together (or none, to use the sequence's calibration)");
    };
    if (!cam_keys.proj) together();
    CameraConfig cam;
    cam.model = cam_keys.model;
    std::vector<double> proj, dist;
    if (cam.model == "equidistant") {
      // VINS-Mono's KANNALA_BRANDT: theta_d = theta + k2 theta^3 + k3 theta^5 + k4 theta^7 +
      // k5 theta^9, the equidistant model's k1..k4; mu, mv, u0, v0 are fx, fy, cx, cy.
      proj = MapValues(*cam_keys.proj, cam_keys.proj_file, "projection_parameters",
                       {"k2", "k3", "k4", "k5", "mu", "mv", "u0", "v0"});
      dist = {proj[0], proj[1], proj[2], proj[3]};
      proj.erase(proj.begin(), proj.begin() + 4);
      if (cam_keys.dist)
        ConfigError(cam_keys.dist_file, "distortion_parameters",
                    "KANNALA_BRANDT has its coefficients in projection_parameters (k2..k5)");
    } else {
      proj = MapValues(*cam_keys.proj, cam_keys.proj_file, "projection_parameters",
                       {"fx", "fy", "cx", "cy"});
      dist = cam_keys.dist ? MapValues(*cam_keys.dist, cam_keys.dist_file,
                                       "distortion_parameters", {"k1", "k2", "p1", "p2"})
                           : std::vector<double>{0, 0, 0, 0};
    }
    if (!cam_keys.width || !cam_keys.height) together();
    cam.width = *cam_keys.width;
    cam.height = *cam_keys.height;
    cam.fx = proj[0];
    cam.fy = proj[1];
    cam.cx = proj[2];
    cam.cy = proj[3];
    cam.distortion = dist;
    cam.source = cam_file;
    try {
      cam.Validate();
    } catch (const std::exception& ex) {
      throw std::runtime_error(cam_file + ": camera: " + ex.what());
    }
    c.camera = cam;
  }
  if (std::abs(e.td_s) >= e.max_abs_td_s)
    ConfigError(file, "td",
                "must be within +-max_abs_td (" + std::to_string(e.max_abs_td_s) + " s)");
  if (c.R_i_c.has_value() != c.p_i_c.has_value())
    throw std::runtime_error(file + ": give extrinsicRotation and extrinsicTranslation together");
  ApplyVariant(&c);
  try {
    c.estimator.depth.Validate();
    c.tracker.Validate();
    c.init.Validate();
  } catch (const std::exception& ex) {
    throw std::runtime_error(file + ": " + ex.what());
  }
  return c;
}

}  // namespace mdevio::vio
