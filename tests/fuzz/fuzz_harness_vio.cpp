// The VIO configuration's fuzz harness (fuzz_harness.h).
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "fuzz_harness.h"
#include "fuzz_scratch.h"
#include "vio_config.h"

namespace mdevio::fuzz {

bool FuzzVioConfig(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string marker = "#cam0_calib_file\n";
  const std::size_t split = text.find(marker);
  const std::string config = text.substr(0, split);
  const std::string camera =
      split == std::string::npos ? std::string() : text.substr(split + marker.size());
  const std::string path = ScratchPath("config.yaml");
  WriteBytes(path, config.data(), config.size());
  WriteBytes(ScratchPath("cam0.yaml"), camera.data(), camera.size());
  vio::VioConfig c;
  try {
    c = vio::LoadVioConfig(path);
  } catch (const std::runtime_error&) {
    return false;  // LoadVioConfig's documented failure (YAML::Exception is one too)
  }
  // What a loaded configuration promises (vio_config.h).
  Require(c.R_i_c.has_value() == c.p_i_c.has_value(), "extrinsic rotation without translation");
  if (c.R_i_c) {
    const Eigen::Matrix3d& R = *c.R_i_c;
    Require((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-9 &&
                R.determinant() > 0,
            "R_i_c is not a rotation");
    Require(c.p_i_c->allFinite(), "p_i_c is not finite");
  }
  if (c.camera) {
    Require(c.camera->width >= 1 && c.camera->height >= 1, "camera size below 1");
    Require(std::isfinite(c.camera->fx) && std::isfinite(c.camera->fy), "focal length not finite");
  }
  Require(std::abs(c.estimator.td_s) < c.estimator.max_abs_td_s, "td outside +-max_abs_td");
  Require(!c.freq_hz || *c.freq_hz >= 0, "negative freq");
  Require(c.depth.queue_capacity >= 1, "depth queue capacity below 1");
  Require(c.depth.onnx_input_side >= 14 && c.depth.onnx_input_side % 14 == 0,
          "onnx_input_side not a positive multiple of 14");
  return true;
}

}  // namespace mdevio::fuzz
