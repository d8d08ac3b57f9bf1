#include "aggregate/vlad.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_support.h"

namespace vpr {
namespace {

// Two clusters in 2-D, three patches: hand-checkable residual sums.
TEST(HardVlad, HandCheckedTwoClusters) {
  const Vocabulary v = Vocabulary::FromCenters({0.5f, 0.0f, 0.0f, 0.8f}, 2, 2);
  FeatureGrid g;
  g.image = "hand";
  g.h = 1;
  g.w = 3;
  g.dim = 2;
  g.data = {2.0f, 0.0f, 0.0f, 3.0f, 1.0f, 0.1f};  // normalised: (1,0), (0,1), ~(0.995, 0.0995)
  const AssignedFeatures a = AssignFeatures(g, v);
  EXPECT_EQ(a.labels, (std::vector<int>{0, 1, 0}));
  EXPECT_FLOAT_EQ(a.residuals[0], 0.5f);  // (1,0) - (0.5, 0)
  EXPECT_FLOAT_EQ(a.residuals[3], 0.2f);  // (0,1) - (0, 0.8)
  RegionSet R(2, 3);
  R.Set(0, 0);
  R.Set(0, 1);  // region 0 = patches 0, 1: one patch per cluster
  R.Set(1, 1);  // region 1 = patch 1 only: cluster 0 empty
  const std::vector<double> V = HardVlad(a, R);
  // Region 0: cluster blocks (0.5, 0) and (0, 0.2) each intra-normalised to unit length -> (1,0,0,1)/sqrt(2).
  const double r2 = 1.0 / std::sqrt(2.0);
  EXPECT_NEAR(V[0], r2, 1e-12);
  EXPECT_NEAR(V[1], 0.0, 1e-12);
  EXPECT_NEAR(V[2], 0.0, 1e-12);
  EXPECT_NEAR(V[3], r2, 1e-12);
  // Region 1: empty cluster stays zero, the other block is the unit vector (0, 1).
  EXPECT_EQ(V[4], 0.0);
  EXPECT_EQ(V[5], 0.0);
  EXPECT_NEAR(V[6], 0.0, 1e-12);
  EXPECT_NEAR(V[7], 1.0, 1e-12);
}

TEST(HardVlad, FactorisedEqualsNaive) {
  std::mt19937 rng(7);
  std::normal_distribution<float> n01;  // test data only: no cross-library reproducibility needed
  const int C = 5, D = 7, h = 4, w = 6, S = 9;
  std::vector<float> centres(C * D);
  for (auto& x : centres) x = n01(rng) * 0.5f;
  const Vocabulary v = Vocabulary::FromCenters(centres, C, D);
  FeatureGrid g;
  g.image = "rand";
  g.h = h;
  g.w = w;
  g.dim = D;
  g.data.resize(h * w * D);
  for (auto& x : g.data) x = n01(rng);
  const AssignedFeatures a = AssignFeatures(g, v);
  RegionSet R(S, h * w);
  std::bernoulli_distribution coin(0.3);
  for (int s = 0; s < S; ++s)
    for (int p = 0; p < h * w; ++p)
      if (coin(rng)) R.Set(s, p);
  const auto fast = HardVlad(a, R), naive = HardVladNaive(a, R);
  ASSERT_EQ(fast.size(), naive.size());
  for (size_t i = 0; i < fast.size(); ++i) EXPECT_NEAR(fast[i], naive[i], 1e-12) << i;
  // Every row is unit norm (or zero for an empty region).
  for (int s = 0; s < S; ++s) {
    double n = 0;
    for (int i = 0; i < C * D; ++i) n += fast[s * C * D + i] * fast[s * C * D + i];
    EXPECT_NEAR(n, R.RowCount(s) ? 1.0 : 0.0, 1e-12);
  }
}

TEST(Vocabulary, DimensionMismatchIsAnError) {
  const Vocabulary v = Vocabulary::FromCenters(std::vector<float>(4 * 3, 0.5f), 4, 3, "vocab.pt");
  FeatureGrid g;
  g.image = "img7.jpg";
  g.h = g.w = 1;
  g.dim = 5;
  g.data.assign(5, 1.0f);
  EXPECT_THROW_WITH(AssignFeatures(g, v), "img7.jpg", "D=5", "vocab.pt", "D=3");
}

}  // namespace
}  // namespace vpr
