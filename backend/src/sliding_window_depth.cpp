// SlidingWindowEstimator, the depth priors (paper 3.3-3.6; docs/depth.md): depth maps sampled
// at the features, per-frame affine alignment, MDI, and the r_D and r_O residuals that are
// rebuilt before every solve. The problem, solve and marginalization are in
// sliding_window_estimator.cpp.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mdevio/backend/sliding_window_estimator.h"
#include "mdevio/depth/mde_depth_initialization.h"
#include "mdevio/depth/ordinal_pair_selection.h"
#include "mdevio/depth/variance_gate.h"
#include "mdevio/factors/depth_prior_factor.h"
#include "mdevio/factors/ordinal_hinge_factor.h"
#include "mdevio/frontend/depth_map.h"
#include "mdevio/frontend/depth_sampling.h"
#include "sliding_window_frame.h"

namespace mdevio::backend {

bool SlidingWindowEstimator::AddDepthMap(int64_t image_t_ns, const cv::Mat& map, DepthKind kind,
                                         const cv::Size& image_size) {
  if (map.empty())
    throw std::invalid_argument("SlidingWindowEstimator::AddDepthMap: empty map for frame " +
                                std::to_string(image_t_ns));
  CheckDepthMap(map, image_size, "SlidingWindowEstimator::AddDepthMap");
  for (auto& f : window_)
    if (f->image_t_ns == image_t_ns) {
      SampleDepthMap(f.get(), map, kind, image_size);
      return true;
    }
  if (window_.empty() || image_t_ns > window_.back()->image_t_ns) {
    // Its frame is still to come (a synchronous provider): keep it until then, a few at most.
    pending_maps_[image_t_ns] = PendingMap{map, kind, image_size};
    while (pending_maps_.size() > 8) {
      pending_maps_.erase(pending_maps_.begin());
      ++depth_map_stats_.pending_dropped;
    }
    return true;
  }
  ++depth_map_stats_.too_late;
  return false;
}

void SlidingWindowEstimator::SampleDepthMap(Frame* f, const cv::Mat& map, DepthKind kind,
                                            const cv::Size& image_size) {
  // Everything downstream works in inverse depth: metric maps are inverted here.
  auto inverse = [kind](float v) {
    if (!std::isfinite(v) || !(v > 0.0f)) return std::nan("");
    return kind == DepthKind::kMetric ? 1.0 / v : static_cast<double>(v);
  };
  for (auto& [id, feat] : features_.features())
    for (FeatureObservation& o : feat.observations) {
      if (o.frame_id != f->id) continue;
      o.mde = inverse(SampleDepth(map, kind, DepthSampling::kMedian3x3, o.pixel, image_size));
      o.mde_max =
          inverse(SampleDepth(map, kind, DepthSampling::kMaxInverse5x5, o.pixel, image_size));
    }
  f->has_map = true;
  ++depth_map_stats_.attached;
}

double SlidingWindowEstimator::RaySpanCos(const Feature& f, const CameraPoses& poses) {
  // Cosine of the angle between the anchor's ray and the newest observation's, in the world.
  const FeatureObservation& a = f.observations.front();
  const FeatureObservation& b = f.observations.back();
  const Eigen::Vector3d r0 = poses.at(a.frame_id).linear() * a.point.normalized();
  const Eigen::Vector3d r1 = poses.at(b.frame_id).linear() * b.point.normalized();
  return r0.dot(r1);
}

double SlidingWindowEstimator::InverseDepthInformation(const Feature& f,
                                                       const CameraPoses& poses) const {
  // The observation in camera j of anchor ray m at inverse depth lambda projects q / q_z with
  // q = R_ja m + lambda t_ja (scaling by lambda leaves the projection unchanged), so
  // d pi / d lambda = (t_xy q_z - q_xy t_z) / q_z^2.
  const FeatureObservation& a = f.observations.front();
  const Eigen::Isometry3d& T_w_a = poses.at(a.frame_id);
  const double w = options_.focal_length_px / options_.pixel_sigma_px;
  double info = 0.0;
  for (size_t k = 1; k < f.observations.size(); ++k) {
    const Eigen::Isometry3d T_j_a = poses.at(f.observations[k].frame_id).inverse() * T_w_a;
    const Eigen::Vector3d t = T_j_a.translation();
    const Eigen::Vector3d q = T_j_a.linear() * a.point + f.inv_depth[0] * t;
    if (!(q.z() > 0.0)) continue;
    const Eigen::Vector2d J = (t.head<2>() * q.z() - q.head<2>() * t.z()) / (q.z() * q.z());
    info += J.squaredNorm();
  }
  return info * w * w;
}

bool SlidingWindowEstimator::FrameAffine(const Frame& f, double* s, double* t) const {
  if (!f.has_map) return false;
  if (options_.depth.alignment.per_frame) {
    if (!f.aligned) return false;
    *s = f.align_s;
    *t = f.align_t;
    return true;
  }
  if (!alignment_.valid()) return false;
  *s = alignment_.s();
  *t = alignment_.t();
  return true;
}

double SlidingWindowEstimator::AlignedValue(const FeatureObservation& o) const {
  double s = 0, t = 0;
  if (!std::isfinite(o.mde) || !FrameAffine(*frames_by_id_.at(o.frame_id), &s, &t))
    return std::nan("");
  return s * o.mde + t;
}

void SlidingWindowEstimator::CarriedPredictions(const Feature& f, const CameraPoses& poses,
                                                std::vector<double>* carried) const {
  carried->clear();
  const Eigen::Isometry3d T_ca_w = poses.at(f.anchor_frame()).inverse();
  for (const FeatureObservation& o : f.observations) {
    const double l = AlignedValue(o);
    if (!(l > 0.0)) continue;
    const Eigen::Vector3d X = T_ca_w * (poses.at(o.frame_id) * (o.point / l));
    if (X.z() > options_.features.min_depth_m) carried->push_back(1.0 / X.z());
  }
}

void SlidingWindowEstimator::AlignDepthAndInitialize(EstimatorFrameOutput* out) {
  const depth::DepthPriorOptions& d = options_.depth;
  for (const auto& f : window_) out->window_frames_with_map += f->has_map ? 1 : 0;
  const CameraPoses poses = CameraPosesOfWindow();
  const double cos_align = std::cos(d.alignment.min_ray_angle_deg * M_PI / 180.0);
  // Correspondences (network value, inverse depth) in the camera of `frame` (per_frame) or in
  // each feature's anchor (the window-wide fit of the paper): features the geometry placed (not
  // MDI's, which would be circular), seen often enough for their depth to mean something.
  auto correspondences = [&](const Frame* frame) {
    std::vector<depth::DepthCorrespondence> corr;
    for (const auto& [id, feat] : features_.features()) {
      if (!feat.in_problem || feat.depth_from_mde || feat.observations.size() < 3 ||
          RaySpanCos(feat, poses) > cos_align)
        continue;
      const FeatureObservation* o = frame ? feat.Find(frame->id) : &feat.observations.front();
      if (!o || !std::isfinite(o->mde)) continue;
      double lambda = feat.inv_depth[0];
      if (frame && o->frame_id != feat.anchor_frame()) {
        const Eigen::Vector3d X = poses.at(o->frame_id).inverse() *
                                  (poses.at(feat.anchor_frame()) *
                                   (feat.observations.front().point / feat.inv_depth[0]));
        if (!(X.z() > options_.features.min_depth_m)) continue;
        lambda = 1.0 / X.z();
      }
      corr.push_back({o->mde, lambda});
    }
    return corr;
  };
  auto report = [&](const depth::AffineFit& fit) {
    out->alignment_correspondences = fit.num_correspondences;
    out->alignment_inliers = fit.num_inliers;
    out->alignment_refused = fit.ok ? "" : fit.refused;
  };
  // An MDI depth joins the correspondences once the geometry carries it (its rays span
  // min_ray_angle_deg); else, with MDI initializing most new features, the fit would starve.
  for (auto& [id, feat] : features_.features())
    if (feat.depth_from_mde && feat.in_problem && RaySpanCos(feat, poses) <= cos_align)
      feat.depth_from_mde = false;
  if (d.alignment.per_frame) {
    // Each map gets its own (s, t) when first used, the EMA running over the maps in time order:
    // networks normalize every frame on its own content, so one (s, t) for the window is off by
    // the frame-to-frame change of that normalization (docs/depth.md). A map whose own fit is
    // refused is not used at all: an older (s, t) would be wrong for it.
    for (auto& f : window_) {
      if (!f->has_map || f->align_tried) continue;
      f->align_tried = true;
      const depth::AffineFit fit = alignment_.Update(correspondences(f.get()));
      report(fit);
      if (!fit.ok) continue;
      f->aligned = true;
      f->align_s = alignment_.s();
      f->align_t = alignment_.t();
    }
  } else {
    report(alignment_.Update(correspondences(nullptr)));
  }
  out->alignment_valid = alignment_.valid();
  out->alignment_s = alignment_.s();
  out->alignment_t = alignment_.t();
  if (!d.mdi) return;
  const double min_depth = options_.features.min_depth_m;
  std::vector<double> carried;
  depth::DepthPriorOptions gate_on = d;  // mdi_gate means nothing without the variance test
  gate_on.gate = true;
  for (auto& [id, feat] : features_.features()) {
    if (feat.has_depth || feat.observations.size() < 2) continue;
    const FeatureObservation& a = feat.observations.front();
    const FeatureObservation& j = feat.observations.back();
    double s = 0, t = 0;
    if (!std::isfinite(a.mde_max) || !FrameAffine(*frames_by_id_.at(a.frame_id), &s, &t))
      continue;
    const double lambda = s * a.mde_max + t;
    if (!(lambda > 1.0 / options_.features.max_depth_m && lambda < 1.0 / min_depth)) continue;
    const Eigen::Isometry3d T_cj_ca = poses.at(j.frame_id).inverse() * poses.at(a.frame_id);
    if (!(depth::MdiReprojectionErrorPx(a.point, lambda, T_cj_ca, j.point,
                                        options_.focal_length_px, min_depth) < d.tau_px))
      continue;  // eq. 3
    if (d.mdi_gate) {
      CarriedPredictions(feat, poses, &carried);  // they must agree (eq. 2)
      if (!(depth::GateWeight(carried, gate_on) > 0.0)) continue;
    }
    feat.inv_depth[0] = lambda;
    feat.has_depth = true;
    feat.depth_from_mde = true;
    ++out->mdi_initialized;
  }
}

void SlidingWindowEstimator::AddDepthResiduals(EstimatorFrameOutput* out) {
  const depth::DepthPriorOptions& d = options_.depth;
  const CameraPoses poses = CameraPosesOfWindow();
  if (d.depth_residuals && d.w_D > 0.0) {
    const double cos_align = std::cos(d.alignment.min_ray_angle_deg * M_PI / 180.0);
    std::vector<double> carried;
    for (auto& [id, feat] : features_.features()) {
      if (!feat.in_problem) continue;
      const FeatureObservation& a = feat.observations.front();
      double s = 0, t = 0;
      if (!std::isfinite(a.mde) || !FrameAffine(*frames_by_id_.at(a.frame_id), &s, &t) ||
          !(s * a.mde + t > 0.0))
        continue;
      CarriedPredictions(feat, poses, &carried);
      const double w_gate = depth::GateWeight(carried, d);
      if (!(w_gate > 0.0)) {
        ++out->depth_gated_out;
        continue;
      }
      const double target = s * a.mde + t;
      if (d.geometric_check && !feat.depth_from_mde && RaySpanCos(feat, poses) <= cos_align &&
          std::abs(feat.inv_depth[0] - target) > d.alignment.inlier_ratio * feat.inv_depth[0]) {
        ++out->depth_disagreeing;
        continue;
      }
      double w_eff = w_gate;  // as a fraction of w_D
      if (d.complement_geometry) {
        w_eff -= InverseDepthInformation(feat, poses) / d.w_D;
        if (!(w_eff > 0.0)) {
          ++out->depth_geometry_sufficient;
          continue;
        }
      }
      feat.depth_residual = problem_->AddResidualBlock(
          new DepthPriorFactor(a.mde, s, t, d.w_D, w_eff), depth_huber_.get(),
          feat.inv_depth);  // eq. 5
      ++out->depth_priors;
    }
  }
  if (d.ordinal && d.w_O > 0.0 && d.max_ordinal_pairs > 0) {
    // The current frame: the newest one whose map has arrived.
    const Frame* current = nullptr;
    for (auto it = window_.rbegin(); it != window_.rend() && !current; ++it)
      if ((*it)->has_map) current = it->get();
    if (!current) return;
    std::unordered_map<int64_t, size_t> earlier_index;
    std::vector<std::map<int64_t, double>> earlier;
    for (const auto& f : window_)
      if (f->has_map && f.get() != current) {
        earlier_index[f->id] = earlier.size();
        earlier.emplace_back();
      }
    std::vector<depth::OrdinalCandidate> candidates;
    for (const auto& [id, feat] : features_.features()) {
      if (!feat.in_problem) continue;
      for (const FeatureObservation& o : feat.observations) {
        if (!std::isfinite(o.mde)) continue;
        if (o.frame_id == current->id) {
          candidates.push_back(depth::OrdinalCandidate{id, feat.anchor_frame(), o.pixel, o.mde});
        } else if (auto e = earlier_index.find(o.frame_id); e != earlier_index.end()) {
          earlier[e->second][id] = o.mde;
        }
      }
    }
    OrdinalHingeParams hp;
    hp.w_O = d.w_O;
    hp.eps_ratio = d.eps_ratio;
    for (const depth::OrdinalPair& p : depth::SelectOrdinalPairs(candidates, earlier, d)) {
      Feature& near = features_.features().at(p.near_id);
      Feature& far = features_.features().at(p.far_id);
      ordinal_residuals_.push_back(OrdinalResidual{
          p.near_id, p.far_id,
          problem_->AddResidualBlock(new OrdinalHingeFactor(hp), nullptr, near.inv_depth,
                                     far.inv_depth)});  // eq. 6
      ++out->ordinal_priors;
    }
  }
}

void SlidingWindowEstimator::RemoveDepthResiduals() {
  for (auto& [id, feat] : features_.features())
    if (feat.depth_residual) {
      problem_->RemoveResidualBlock(feat.depth_residual);
      feat.depth_residual = nullptr;
    }
  for (const OrdinalResidual& r : ordinal_residuals_) problem_->RemoveResidualBlock(r.id);
  ordinal_residuals_.clear();
}

void SlidingWindowEstimator::ForgetDepthResiduals(int64_t feature_id) {
  auto it = features_.features().find(feature_id);
  if (it != features_.features().end()) it->second.depth_residual = nullptr;
  ordinal_residuals_.erase(
      std::remove_if(ordinal_residuals_.begin(), ordinal_residuals_.end(),
                     [&](const OrdinalResidual& r) {
                       return r.near_id == feature_id || r.far_id == feature_id;
                     }),
      ordinal_residuals_.end());
}

}  // namespace mdevio::backend
