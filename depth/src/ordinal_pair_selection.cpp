#include "mdevio/depth/ordinal_pair_selection.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <unordered_map>

namespace mdevio::depth {

std::vector<OrdinalPair> SelectOrdinalPairs(const std::vector<OrdinalCandidate>& current,
                                            const std::vector<std::map<int64_t, double>>& earlier,
                                            const DepthPriorOptions& o) {
  std::vector<OrdinalPair> candidates;
  const double tau2 = o.tau_dist_px * o.tau_dist_px;
  for (size_t a = 0; a < current.size(); ++a) {
    const OrdinalCandidate& ca = current[a];
    if (!(ca.d > 0.0) || !std::isfinite(ca.d)) continue;
    for (size_t b = a + 1; b < current.size(); ++b) {
      const OrdinalCandidate& cb = current[b];
      if (cb.group != ca.group || !(cb.d > 0.0) || !std::isfinite(cb.d)) continue;
      const double dist2 = (ca.pixel - cb.pixel).squaredNorm();
      if (!(dist2 < tau2)) continue;                                            // (i)
      if (!(std::abs(ca.d - cb.d) > o.eta * std::max(ca.d, cb.d))) continue;  // (ii)
      const bool a_near = ca.d > cb.d;
      bool stable = true;                                                       // (iii)
      for (const auto& frame : earlier) {
        const auto ia = frame.find(ca.id), ib = frame.find(cb.id);
        if (ia == frame.end() || ib == frame.end()) continue;
        if ((ia->second > ib->second) != a_near || ia->second == ib->second) {
          stable = false;
          break;
        }
      }
      if (!stable) continue;
      OrdinalPair p;
      p.near_id = a_near ? ca.id : cb.id;
      p.far_id = a_near ? cb.id : ca.id;
      p.pixel_distance = std::sqrt(dist2);
      candidates.push_back(p);
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const OrdinalPair& x, const OrdinalPair& y) {
    return std::tie(x.pixel_distance, x.near_id, x.far_id) <
           std::tie(y.pixel_distance, y.near_id, y.far_id);
  });
  std::vector<OrdinalPair> out;
  std::unordered_map<int64_t, int> uses;
  for (const OrdinalPair& p : candidates) {
    if (static_cast<int>(out.size()) >= o.max_ordinal_pairs) break;
    if (uses[p.near_id] >= o.max_pairs_per_feature || uses[p.far_id] >= o.max_pairs_per_feature)
      continue;
    ++uses[p.near_id];
    ++uses[p.far_id];
    out.push_back(p);
  }
  return out;
}

}  // namespace mdevio::depth
