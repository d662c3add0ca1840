// Ordinal-pair selection (paper 3.6): locality, margin, temporal sign stability, budget.
#include <gtest/gtest.h>

#include "mdevio/depth/ordinal_pair_selection.h"

namespace mdevio::depth {
namespace {

OrdinalCandidate C(int64_t id, double u, double v, double d, int64_t group = 0) {
  return OrdinalCandidate{id, group, Eigen::Vector2d(u, v), d};
}

TEST(OrdinalPairSelection, AppliesLocalityMarginAndGroup) {
  DepthPriorOptions o;  // tau_dist 60 px, eta 0.05
  const std::vector<OrdinalCandidate> cur = {
      C(1, 100, 100, 1.00),  // near
      C(2, 130, 100, 0.50),  // 30 px away, far: a pair (1 near, 2 far)
      C(3, 300, 100, 0.20),  // 170 px from everyone: no pair
      C(4, 100, 140, 0.98),  // 40 px from 1 but within the 5 % margin of it; a pair with 2
      C(5, 110, 110, 0.10, /*group=*/9),  // another anchor: never paired
  };
  const auto pairs = SelectOrdinalPairs(cur, {}, o);
  ASSERT_EQ(pairs.size(), 2u);
  // Nearest first: (1, 2) at 30 px, then (4, 2) at 50 px.
  EXPECT_EQ(pairs[0].near_id, 1);
  EXPECT_EQ(pairs[0].far_id, 2);
  EXPECT_NEAR(pairs[0].pixel_distance, 30.0, 1e-12);
  EXPECT_EQ(pairs[1].near_id, 4);
  EXPECT_EQ(pairs[1].far_id, 2);
}

TEST(OrdinalPairSelection, OneSignReversalInAnEarlierFrameRejectsThePair) {
  DepthPriorOptions o;
  const std::vector<OrdinalCandidate> cur = {C(1, 0, 0, 1.0), C(2, 10, 0, 0.5),
                                             C(3, 0, 10, 0.4)};
  // Frame A saw all three in the same order; frame B saw 2 nearer than 1.
  const std::vector<std::map<int64_t, double>> earlier = {{{1, 0.9}, {2, 0.6}, {3, 0.3}},
                                                          {{1, 0.5}, {2, 0.7}}};
  const auto pairs = SelectOrdinalPairs(cur, earlier, o);
  for (const auto& p : pairs) EXPECT_FALSE((p.near_id == 1 && p.far_id == 2)) << "reversed pair";
  // (1, 3) and (2, 3) were consistent wherever both were seen.
  EXPECT_EQ(pairs.size(), 2u);
}

TEST(OrdinalPairSelection, RespectsTheBudgets) {
  DepthPriorOptions o;
  o.max_ordinal_pairs = 5;
  o.max_pairs_per_feature = 2;
  std::vector<OrdinalCandidate> cur;
  for (int i = 0; i < 20; ++i) cur.push_back(C(i, 5.0 * i, 0, 1.0 + 0.1 * i));
  const auto pairs = SelectOrdinalPairs(cur, {}, o);
  EXPECT_EQ(pairs.size(), 5u);
  std::map<int64_t, int> uses;
  for (const auto& p : pairs) {
    ++uses[p.near_id];
    ++uses[p.far_id];
    EXPECT_GT(cur[p.near_id].d, cur[p.far_id].d);
  }
  for (const auto& [id, n] : uses) EXPECT_LE(n, 2) << "feature " << id;
}

TEST(OrdinalPairSelection, SkipsInvalidValues) {
  DepthPriorOptions o;
  const std::vector<OrdinalCandidate> cur = {C(1, 0, 0, std::nan("")), C(2, 10, 0, 0.5),
                                             C(3, 0, 10, -1.0)};
  EXPECT_TRUE(SelectOrdinalPairs(cur, {}, o).empty());
}

}  // namespace
}  // namespace mdevio::depth
