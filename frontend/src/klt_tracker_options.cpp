#include "mdevio/frontend/klt_tracker_options.h"

#include <ostream>
#include <sstream>
#include <stdexcept>

namespace mdevio {
namespace {

template <typename T>
[[noreturn]] void Fail(const char* field, const T& value, const char* what) {
  std::ostringstream os;
  os << "KltTrackerOptions: field '" << field << "' " << what << ", got " << value;
  throw std::invalid_argument(os.str());
}

}  // namespace

void KltTrackerOptions::Validate() const {
  if (max_features <= 0) Fail("max_features", max_features, "must be > 0");
  if (!(min_distance_px >= 0.0)) Fail("min_distance_px", min_distance_px, "must be >= 0");
  if (!(corner_quality > 0.0 && corner_quality < 1.0)) {
    Fail("corner_quality", corner_quality, "must be in (0, 1)");
  }
  if (corner_block_size < 3 || corner_block_size % 2 == 0) {
    Fail("corner_block_size", corner_block_size, "must be odd and >= 3");
  }
  if (!(corner_min_eigenvalue >= 0.0 && corner_min_eigenvalue < 1e6)) {
    Fail("corner_min_eigenvalue", corner_min_eigenvalue, "must be in [0, 1e6) (grey levels / px)^2");
  }
  if (lk_window_px < 3 || lk_window_px % 2 == 0) {
    Fail("lk_window_px", lk_window_px, "must be odd and >= 3");
  }
  if (lk_max_level < 0 || lk_max_level > 8) Fail("lk_max_level", lk_max_level, "must be in [0, 8]");
  if (lk_max_iterations <= 0) Fail("lk_max_iterations", lk_max_iterations, "must be > 0");
  if (!(lk_epsilon > 0.0)) Fail("lk_epsilon", lk_epsilon, "must be > 0");
  if (!(backward_max_error_px > 0.0)) {
    Fail("backward_max_error_px", backward_max_error_px, "must be > 0");
  }
  if (!(border_px >= 0.0)) Fail("border_px", border_px, "must be >= 0");
  if (!(clahe_clip_limit > 0.0)) Fail("clahe_clip_limit", clahe_clip_limit, "must be > 0");
  if (clahe_tile_grid <= 0) Fail("clahe_tile_grid", clahe_tile_grid, "must be > 0");
  ransac.Validate();
  dift.Validate();
  occlusion_edges.Validate();
}

std::ostream& operator<<(std::ostream& os, const KltTrackerOptions& o) {
  os << "KltTrackerOptions{max_features=" << o.max_features << " min_distance_px=" << o.min_distance_px
     << " corner_quality=" << o.corner_quality << " corner_min_eigenvalue=" << o.corner_min_eigenvalue
     << " detect_on_equalized=" << o.detect_on_equalized << " lk_window_px=" << o.lk_window_px
     << " lk_max_level=" << o.lk_max_level << " backward_check=" << o.backward_check
     << " border_px=" << o.border_px << " fundamental_ransac=" << o.fundamental_ransac
     << " ransac.threshold_px=" << o.ransac.threshold_px << " equalize=" << o.equalize
     << " depth_kind=" << (o.depth_kind == DepthKind::kInverse ? "inverse" : "metric")
     << " dift.enabled=" << o.dift.enabled
     << " dift.variant=" << (o.dift.variant == DiftVariant::kInverse ? "inverse" : "metric")
     << " occlusion_edges.ratio=" << o.occlusion_edges.ratio
     << " occlusion_edges.radius_px=" << o.occlusion_edges.radius_px << "}";
  return os;
}

}  // namespace mdevio
