#include "mdevio/depth/affine_alignment.h"

#include <cmath>
#include <sstream>

namespace mdevio::depth {
namespace {

bool Usable(const DepthCorrespondence& c) {
  return std::isfinite(c.d) && std::isfinite(c.lambda) && c.lambda > 0.0;
}

bool IsInlier(const DepthCorrespondence& c, double s, double t, double ratio) {
  return std::abs(c.lambda - (s * c.d + t)) <= ratio * c.lambda;
}

}  // namespace

AffineFit FitAffineLeastSquares(const std::vector<DepthCorrespondence>& c) {
  // min sum (lambda - s d - t)^2: the 2x2 normal equations. Unweighted: a triangulated inverse
  // depth has about the same absolute error at any depth (sigma_px / (f baseline)).
  AffineFit fit;
  double sw = 0, sd = 0, sl = 0, sdd = 0, sdl = 0;
  for (const DepthCorrespondence& x : c) {
    if (!Usable(x)) continue;
    const double w = 1.0;
    sw += w;
    sd += w * x.d;
    sl += w * x.lambda;
    sdd += w * x.d * x.d;
    sdl += w * x.d * x.lambda;
    ++fit.num_correspondences;
  }
  fit.num_inliers = fit.num_correspondences;
  const double det = sw * sdd - sd * sd;
  // Degenerate when the d spread is negligible against their magnitude.
  if (fit.num_correspondences < 2 || !(det > 1e-12 * sw * sdd)) {
    fit.refused = "degenerate: the network values do not vary";
    return fit;
  }
  fit.s = (sw * sdl - sd * sl) / det;
  fit.t = (sl - fit.s * sd) / sw;
  if (!(fit.s > 0.0) || !std::isfinite(fit.t)) {
    std::ostringstream os;
    os << "least squares gives s = " << fit.s << " <= 0";
    fit.refused = os.str();
    return fit;
  }
  fit.ok = true;
  return fit;
}

AffineFit FitAffine(const std::vector<DepthCorrespondence>& all, const AffineAlignmentOptions& o,
                    std::mt19937_64* rng) {
  std::vector<DepthCorrespondence> c;
  c.reserve(all.size());
  for (const DepthCorrespondence& x : all)
    if (Usable(x)) c.push_back(x);
  AffineFit fit;
  fit.num_correspondences = static_cast<int>(c.size());
  if (fit.num_correspondences < o.min_correspondences) {
    std::ostringstream os;
    os << "too few correspondences (" << c.size() << " < min_correspondences "
       << o.min_correspondences << ")";
    fit.refused = os.str();
    return fit;
  }
  std::uniform_int_distribution<size_t> pick(0, c.size() - 1);
  int best = -1;
  double best_s = 0, best_t = 0;
  for (int it = 0; it < o.ransac_iterations; ++it) {
    const size_t a = pick(*rng), b = pick(*rng);
    const double dd = c[a].d - c[b].d;
    if (a == b || !(std::abs(dd) > 1e-12)) continue;
    const double s = (c[a].lambda - c[b].lambda) / dd;
    if (!(s > 0.0)) continue;  // physical consistency: nearer in the network = nearer in metric
    const double t = c[a].lambda - s * c[a].d;
    int n = 0;
    for (const DepthCorrespondence& x : c) n += IsInlier(x, s, t, o.inlier_ratio) ? 1 : 0;
    if (n > best) {
      best = n;
      best_s = s;
      best_t = t;
    }
  }
  if (best < 0) {
    fit.refused = "no RANSAC sample gave s > 0";
    return fit;
  }
  std::vector<DepthCorrespondence> inliers;
  for (const DepthCorrespondence& x : c)
    if (IsInlier(x, best_s, best_t, o.inlier_ratio)) inliers.push_back(x);
  fit.num_inliers = static_cast<int>(inliers.size());
  if (fit.num_inliers < o.min_inlier_fraction * fit.num_correspondences || fit.num_inliers < 3) {
    std::ostringstream os;
    os << "too few inliers (" << fit.num_inliers << " of " << fit.num_correspondences
       << ", min_inlier_fraction " << o.min_inlier_fraction << ")";
    fit.refused = os.str();
    return fit;
  }
  AffineFit ls = FitAffineLeastSquares(inliers);
  // Refine: the inliers of the least-squares fit, fitted again (twice at most). The sample's
  // band lets in points that the fit through all inliers puts outside it.
  for (int round = 0; round < 2 && ls.ok; ++round) {
    std::vector<DepthCorrespondence> again;
    for (const DepthCorrespondence& x : c)
      if (IsInlier(x, ls.s, ls.t, o.inlier_ratio)) again.push_back(x);
    if (again.size() == inliers.size() || static_cast<int>(again.size()) < 3) break;
    inliers.swap(again);
    ls = FitAffineLeastSquares(inliers);
  }
  fit.num_inliers = static_cast<int>(inliers.size());
  if (!ls.ok) {
    fit.refused = ls.refused;
    return fit;
  }
  fit.ok = true;
  fit.s = ls.s;
  fit.t = ls.t;
  return fit;
}

AffineAlignment::AffineAlignment(const AffineAlignmentOptions& options)
    : options_(options), rng_(options.seed) {
  options_.Validate();
}

AffineFit AffineAlignment::Update(const std::vector<DepthCorrespondence>& c) {
  const AffineFit fit = FitAffine(c, options_, &rng_);
  if (!fit.ok) {
    ++num_refused_;
    return fit;
  }
  if (!valid_) {
    s_ = fit.s;
    t_ = fit.t;
    valid_ = true;
  } else {
    s_ = (1.0 - options_.alpha) * s_ + options_.alpha * fit.s;  // eq. 5
    t_ = (1.0 - options_.alpha) * t_ + options_.alpha * fit.t;
  }
  ++num_updates_;
  return fit;
}

void AffineAlignment::Reset() {
  valid_ = false;
  s_ = 1.0;
  t_ = 0.0;
  rng_.seed(options_.seed);
}

}  // namespace mdevio::depth
