#include "mdevio/backend/feature_manager.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

namespace mdevio::backend {

const FeatureObservation* Feature::Find(int64_t frame_id) const {
  for (const FeatureObservation& o : observations)
    if (o.frame_id == frame_id) return &o;
  return nullptr;
}

FeatureManager::FeatureManager(const FeatureManagerOptions& options) : options_(options) {
  options_.Validate();
}

void FeatureManager::Clear() {
  features_.clear();
  frames_.clear();
}

KeyframeDecision FeatureManager::AddFrame(int64_t frame_id,
                                          const std::map<int64_t, Eigen::Vector3d>& points) {
  std::map<int64_t, NewObservation> observations;
  for (const auto& [id, pt] : points) observations[id].point = pt;
  return AddFrame(frame_id, observations, 0.0);
}

KeyframeDecision FeatureManager::AddFrame(int64_t frame_id,
                                          const std::map<int64_t, NewObservation>& observations,
                                          double td_meas) {
  if (!frames_.empty() && frame_id <= frames_.back())
    throw std::invalid_argument("FeatureManager::AddFrame: frame id " + std::to_string(frame_id) +
                                " is not larger than the newest " +
                                std::to_string(frames_.back()));
  if (!std::isfinite(td_meas))
    throw std::invalid_argument("FeatureManager::AddFrame: td_meas of frame " +
                                std::to_string(frame_id) + " is not finite");
  // Validate everything before changing anything: a bad frame leaves the manager as it was.
  for (const auto& [id, obs] : observations) {
    if (!obs.point.allFinite() || std::abs(obs.point.z() - 1.0) > 1e-6)
      throw std::invalid_argument("FeatureManager::AddFrame: feature " + std::to_string(id) +
                                  " of frame " + std::to_string(frame_id) +
                                  " is not a finite normalized point (x, y, 1)");
    if (!obs.velocity.allFinite())
      throw std::invalid_argument("FeatureManager::AddFrame: feature " + std::to_string(id) +
                                  " of frame " + std::to_string(frame_id) +
                                  " has a non-finite velocity");
  }
  frames_.push_back(frame_id);
  KeyframeDecision d;
  for (const auto& [id, obs] : observations) {
    auto [it, inserted] = features_.try_emplace(id);
    Feature& f = it->second;
    if (inserted) f.id = id;
    else ++d.tracked;
    // A new track has no velocity in its first frame (the tracker measures it against the
    // previous one); the second frame's velocity is the best value for it, and leaving it zero
    // would bias the time offset.
    if (!f.observations.empty() && f.observations.back().velocity.isZero())
      f.observations.back().velocity = obs.velocity;
    f.observations.push_back(
        FeatureObservation{frame_id, obs.point, nullptr, obs.velocity, td_meas, obs.pixel});
  }
  // VINS-Mono's rule: the first two frames, or a frame where tracking got thin,
  // are keyframes; otherwise the parallax between the two frames before the new one decides.
  if (frames_.size() < 3 || d.tracked < options_.min_tracked_for_keyframe) return d;
  const int64_t second = frames_[frames_.size() - 2];
  const int64_t third = frames_[frames_.size() - 3];
  double sum = 0.0;
  int n = 0;
  for (const auto& [id, f] : features_) {
    const FeatureObservation* a = f.Find(third);
    const FeatureObservation* b = a ? f.Find(second) : nullptr;
    if (!b) continue;
    sum += (a->point.head<2>() - b->point.head<2>()).norm();
    ++n;
  }
  if (n == 0) return d;  // nothing shared: certainly a new view
  d.average_parallax_px = sum / n * options_.focal_length_px;
  d.second_newest_is_keyframe = d.average_parallax_px >= options_.keyframe_parallax_px;
  return d;
}

int FeatureManager::Triangulate(const CameraPoses& T_w_c) {
  const double min_cos = std::cos(options_.min_triangulation_angle_deg * M_PI / 180.0);
  int count = 0;
  for (auto& [id, f] : features_) {
    if (f.has_depth || static_cast<int>(f.observations.size()) < options_.min_observations)
      continue;
    const auto anchor_it = T_w_c.find(f.anchor_frame());
    if (anchor_it == T_w_c.end()) continue;
    // Each observation gives two rows of A X = 0 with X homogeneous in the anchor frame.
    Eigen::MatrixXd A(2 * f.observations.size(), 4);
    int rows = 0;
    double min_ray_cos = 1.0;
    const Eigen::Vector3d ray_a = f.observations.front().point.normalized();
    for (const FeatureObservation& o : f.observations) {
      const auto it = T_w_c.find(o.frame_id);
      if (it == T_w_c.end()) continue;
      const Eigen::Isometry3d T_c_a = it->second.inverse() * anchor_it->second;
      Eigen::Matrix<double, 3, 4> P;
      P << T_c_a.rotation(), T_c_a.translation();
      const Eigen::Vector3d p = o.point.normalized();
      A.row(rows++) = p.x() * P.row(2) - p.z() * P.row(0);
      A.row(rows++) = p.y() * P.row(2) - p.z() * P.row(1);
      // Ray of this observation expressed in the anchor frame.
      const Eigen::Vector3d ray = T_c_a.rotation().transpose() * p;
      min_ray_cos = std::min(min_ray_cos, ray.dot(ray_a));
    }
    if (rows < 2 * options_.min_observations || min_ray_cos > min_cos) continue;
    // Null vector of A: the eigenvector of A^T A with the smallest eigenvalue.
    const Eigen::Matrix4d AtA = A.topRows(rows).transpose() * A.topRows(rows);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(AtA);
    const Eigen::Vector4d X = eig.eigenvectors().col(0);
    if (std::abs(X[3]) < 1e-12) continue;
    const double z = X[2] / X[3];
    if (!(z > options_.min_depth_m && z < options_.max_depth_m)) continue;
    f.inv_depth[0] = 1.0 / z;
    f.has_depth = true;
    ++count;
  }
  return count;
}

void FeatureManager::RemoveFrame(int64_t frame_id, const CameraPoses& T_w_c) {
  frames_.erase(std::remove(frames_.begin(), frames_.end(), frame_id), frames_.end());
  for (auto it = features_.begin(); it != features_.end();) {
    Feature& f = it->second;
    auto& obs = f.observations;
    const auto o = std::find_if(obs.begin(), obs.end(),
                                [&](const FeatureObservation& x) { return x.frame_id == frame_id; });
    if (o == obs.end()) {
      ++it;
      continue;
    }
    const bool was_anchor = o == obs.begin();
    const FeatureObservation old_anchor = obs.front();
    obs.erase(o);
    if (obs.empty()) {
      it = features_.erase(it);
      continue;
    }
    if (was_anchor) {
      f.in_problem = false;
      for (FeatureObservation& x : obs) x.residual = nullptr;
      // Move the depth to the new anchor, if both poses are known and it stays in front.
      bool moved = false;
      if (f.has_depth) {
        const auto a = T_w_c.find(old_anchor.frame_id);
        const auto b = T_w_c.find(obs.front().frame_id);
        if (a != T_w_c.end() && b != T_w_c.end()) {
          const Eigen::Vector3d p_w = a->second * (old_anchor.point / f.inv_depth[0]);
          const Eigen::Vector3d p_b = b->second.inverse() * p_w;
          if (p_b.z() > options_.min_depth_m) {
            f.inv_depth[0] = 1.0 / p_b.z();
            moved = true;
          }
        }
      }
      f.has_depth = moved;
    }
    ++it;
  }
}

double FeatureManager::MeanReprojectionErrorPx(const Feature& f, const CameraPoses& T_w_c) const {
  if (!f.has_depth || f.observations.size() < 2) return -1.0;
  const auto a = T_w_c.find(f.anchor_frame());
  if (a == T_w_c.end()) return -1.0;
  const Eigen::Vector3d p_w = a->second * (f.observations.front().point / f.inv_depth[0]);
  double sum = 0.0;
  int n = 0;
  for (size_t k = 1; k < f.observations.size(); ++k) {
    const FeatureObservation& o = f.observations[k];
    const auto it = T_w_c.find(o.frame_id);
    if (it == T_w_c.end()) continue;
    const Eigen::Vector3d p_c = it->second.inverse() * p_w;
    if (!(p_c.z() > options_.min_depth_m)) return -1.0;
    sum += (p_c.head<2>() / p_c.z() - o.point.head<2>()).norm();
    ++n;
  }
  return n > 0 ? sum / n * options_.focal_length_px : -1.0;
}

}  // namespace mdevio::backend
