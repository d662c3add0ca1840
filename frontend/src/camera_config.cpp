#include "mdevio/frontend/camera_config.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mdevio {
namespace {

[[noreturn]] void Fail(const CameraConfig& c, const std::string& field, const std::string& what) {
  std::ostringstream os;
  os << "CameraConfig" << (c.source.empty() ? "" : " (" + c.source + ")") << ": field '" << field
     << "' " << what;
  throw std::invalid_argument(os.str());
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return s;
}

void CheckPositive(const CameraConfig& c, const char* field, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream os;
    os << "must be finite and > 0, got " << v;
    Fail(c, field, os.str());
  }
}

}  // namespace

CameraModelType CameraConfig::Type() const {
  const std::string m = Lower(model);
  if (m == "radtan" || m == "radial-tangential" || m == "pinhole" || m == "plumb_bob") {
    return CameraModelType::kPinholeRadtan;
  }
  if (m == "equidistant" || m == "fisheye" || m == "kannala-brandt") {
    return CameraModelType::kEquidistant;
  }
  Fail(*this, "model",
       "is '" + model + "'; expected 'radtan' (radial-tangential, pinhole) or 'equidistant' (fisheye)");
}

void CameraConfig::Validate() const {
  const CameraModelType type = Type();
  if (width <= 0) Fail(*this, "width", "must be > 0, got " + std::to_string(width));
  if (height <= 0) Fail(*this, "height", "must be > 0, got " + std::to_string(height));
  CheckPositive(*this, "fx", fx);
  CheckPositive(*this, "fy", fy);
  if (!std::isfinite(cx)) Fail(*this, "cx", "must be finite");
  if (!std::isfinite(cy)) Fail(*this, "cy", "must be finite");
  const bool plain_pinhole = Lower(model) == "pinhole" && distortion.empty();
  if (!plain_pinhole && distortion.size() != 4) {
    Fail(*this, "distortion",
         std::string("must hold 4 values (") +
             (type == CameraModelType::kPinholeRadtan ? "k1 k2 p1 p2" : "k1 k2 k3 k4") + "), got " +
             std::to_string(distortion.size()));
  }
  for (std::size_t i = 0; i < distortion.size(); ++i) {
    if (!std::isfinite(distortion[i])) {
      Fail(*this, "distortion[" + std::to_string(i) + "]", "must be finite");
    }
  }
}

}  // namespace mdevio
