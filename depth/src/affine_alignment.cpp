#include "mdevio/depth/affine_alignment.h"

#include <algorithm>
#include <cmath>
#include <numeric>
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

double RankCorrelation(const std::vector<DepthCorrespondence>& c) {
  // Spearman: Pearson's correlation of the ranks (ties share their mean rank).
  const size_t n = c.size();
  if (n < 3) return 0.0;
  auto ranks = [n](const std::vector<double>& v) {
    std::vector<size_t> idx(n);
    std::iota(idx.begin(), idx.end(), size_t{0});
    std::sort(idx.begin(), idx.end(), [&v](size_t a, size_t b) { return v[a] < v[b]; });
    std::vector<double> r(n);
    for (size_t i = 0; i < n;) {
      size_t j = i;
      while (j + 1 < n && v[idx[j + 1]] == v[idx[i]]) ++j;
      for (size_t k = i; k <= j; ++k) r[idx[k]] = 0.5 * static_cast<double>(i + j);
      i = j + 1;
    }
    return r;
  };
  std::vector<double> d(n), l(n);
  for (size_t i = 0; i < n; ++i) d[i] = c[i].d, l[i] = c[i].lambda;
  const std::vector<double> rd = ranks(d), rl = ranks(l);
  const double m = 0.5 * static_cast<double>(n - 1);
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (rd[i] - m) * (rl[i] - m);
    sxx += (rd[i] - m) * (rd[i] - m);
    syy += (rl[i] - m) * (rl[i] - m);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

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
  // A map unrelated to the scene (a failed network, a wrong file) fits some (s > 0, t) too, with
  // s near 0 and t at the mean: refuse unless the values order the features as the geometry
  // does, beyond chance (Spearman's rho, sqrt(n - 1) rho ~ N(0, 1) for unrelated values).
  fit.rank_correlation = RankCorrelation(c);
  const double z = fit.rank_correlation * std::sqrt(static_cast<double>(c.size()) - 1.0);
  if (z < o.min_rank_correlation_z) {
    std::ostringstream os;
    os << "the network does not order the features as the geometry does (rank correlation "
       << fit.rank_correlation << " over " << c.size() << ", z " << z
       << " < min_rank_correlation_z " << o.min_rank_correlation_z << ")";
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
    s_ = (1.0 - options_.alpha) * s_ + options_.alpha * fit.s;  // eq. 4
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
