#include "vio_config.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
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

}  // namespace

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
      c.R_i_c = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    } else if (key == "extrinsicTranslation") {
      const auto m = Matrix(v, file, key, 3);
      c.p_i_c = Eigen::Vector3d(m[0], m[1], m[2]);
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
    } else if (key == "min_features_for_outlier_check") {
      e.min_features_for_outlier_check = Integer(v, file, key, 1);
    } else if (key == "max_abs_td") {
      e.max_abs_td_s = Positive(v, file, key);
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
    } else if (key == "alignment_inlier_ratio") {
      e.depth.alignment.inlier_ratio = Positive(v, file, key);
    } else if (key == "alignment_min_ray_angle") {
      e.depth.alignment.min_ray_angle_deg = NonNegative(v, file, key);
    } else if (key == "alignment_min_correspondences") {
      e.depth.alignment.min_correspondences = Integer(v, file, key, 3);
    } else {
      ConfigError(file, key, "unknown key (see docs/backend.md for the list)");
    }
  }
  if (width || height || dist || proj) {
    if (!width || !height || !proj)
      throw std::runtime_error(file + ": give image_width, image_height and projection_parameters "
                               "together (or none, to use the sequence's calibration)");
    CameraConfig cam;
    cam.model = model;
    cam.width = *width;
    cam.height = *height;
    cam.fx = (*proj)[0];
    cam.fy = (*proj)[1];
    cam.cx = (*proj)[2];
    cam.cy = (*proj)[3];
    cam.distortion = dist ? *dist : std::vector<double>{0, 0, 0, 0};
    cam.source = file;
    try {
      cam.Validate();
    } catch (const std::exception& ex) {
      throw std::runtime_error(file + ": camera: " + ex.what());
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
