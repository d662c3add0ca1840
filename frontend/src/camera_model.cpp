#include "mdevio/frontend/camera_model.h"

#include <cmath>

#include "mdevio/frontend/equidistant_camera.h"
#include "mdevio/frontend/pinhole_radtan_camera.h"

namespace mdevio {

bool CameraModel::LiftToPlane(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const {
  Eigen::Vector3d ray;
  if (!LiftToRay(pixel, &ray)) return false;
  // Rays within ~0.06 deg of 90 degrees have no useful plane point.
  if (ray.z() <= 1e-3) return false;
  *xy = ray.head<2>() / ray.z();
  return true;
}

bool CameraModel::IsInImage(const Eigen::Vector2d& pixel, double border_px) const {
  return pixel.x() >= border_px && pixel.y() >= border_px &&
         pixel.x() <= width() - 1.0 - border_px && pixel.y() <= height() - 1.0 - border_px;
}

std::unique_ptr<CameraModel> CreateCameraModel(const CameraConfig& config) {
  config.Validate();
  switch (config.Type()) {
    case CameraModelType::kPinholeRadtan:
      return std::make_unique<PinholeRadtanCamera>(config);
    case CameraModelType::kEquidistant:
      return std::make_unique<EquidistantCamera>(config);
  }
  return nullptr;  // unreachable: Type() throws for unknown names
}

}  // namespace mdevio
