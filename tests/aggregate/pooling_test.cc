// SAP / GAP / GeM (aggregate/pooling.h), soft VLAD (aggregate/soft_vlad.h), sap-mask (aggregate/sap_mask.h) and the
// nearest mask-to-grid rule (segments/grid_nearest.h): hand-worked 3x3 grids and factorised = naive on random data.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aggregate/pooling.h"
#include "aggregate/sap_mask.h"
#include "aggregate/soft_vlad.h"
#include "segments/grid_nearest.h"
#include "test_support.h"

namespace vpr {
namespace {

double MaxAbsDiff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

// A 3x3 grid, D = 2, patch p = row-major index: the features of the hand-worked cases.
std::vector<float> HandFeatures() {
  return {1, 0, 0, 1, 0.6f, 0.8f,   // row 0
          -1, 0, 0, -1, 0.8f, 0.6f,  // row 1
          1, 0, 1, 0, 0, 1};         // row 2
}

RegionSet Regions(int n, std::initializer_list<std::initializer_list<int>> rows) {
  RegionSet R(static_cast<int>(rows.size()), n);
  int r = 0;
  for (const auto& row : rows) {
    for (int p : row) R.Set(r, p);
    ++r;
  }
  return R;
}

TEST(SegmentAveragePool, HandWorked3x3) {
  const auto f = HandFeatures();
  // Region 0 = patches {0, 1, 2}: ((1 + 0 + 0.6) / 3, (0 + 1 + 0.8) / 3); region 1 = {3, 5}: (-0.1, 0.3);
  // region 2 empty: zero row.
  const RegionSet R = Regions(9, {{0, 1, 2}, {3, 5}, {}});
  const auto v = SegmentAveragePool(f, 2, R);
  EXPECT_NEAR(v[0], 1.6 / 3, 1e-7);
  EXPECT_NEAR(v[1], 1.8 / 3, 1e-7);
  EXPECT_NEAR(v[2], -0.1, 1e-7);
  EXPECT_NEAR(v[3], 0.3, 1e-7);
  EXPECT_EQ(v[4], 0.0);
  EXPECT_EQ(v[5], 0.0);
  const auto g = GlobalAveragePool(f, 2);  // column sums 3.4 and 2.4 over 9 patches
  EXPECT_NEAR(g[0], 3.4 / 9, 1e-7);
  EXPECT_NEAR(g[1], 2.4 / 9, 1e-7);
}

TEST(GemPool, HandWorked3x3SignedAndClamped) {
  const auto f = HandFeatures();
  const RegionSet R = Regions(9, {{0, 1}, {3, 4}});
  // Signed, p = 3: region 0 dims (1^3 + 0) / 2 = 0.5 -> 0.5^(1/3); region 1: (-1 + 0) / 2 -> -(0.5^(1/3)).
  const auto v = GemPool(f, 2, R, {});
  const double c = std::cbrt(0.5);
  EXPECT_NEAR(v[0], c, 1e-12);
  EXPECT_NEAR(v[1], c, 1e-12);
  EXPECT_NEAR(v[2], -c, 1e-12);
  EXPECT_NEAR(v[3], -c, 1e-12);
  // Clamped: negatives become 1e-6, so region 1 is ((1e-6)^3 + (1e-6)^3 / 2)^(1/3) = 1e-6 in both dims.
  const auto w = GemPool(f, 2, R, {3.0, GemNegatives::kClamp});
  EXPECT_NEAR(w[0], c, 1e-9);
  EXPECT_NEAR(w[2], 1e-6, 1e-12);
  EXPECT_NEAR(w[3], 1e-6, 1e-12);
}

TEST(GemPool, POneIsAverageAndLargePTendsToMax) {
  std::mt19937 rng(3);
  std::normal_distribution<float> n01;
  const int N = 20, D = 6;
  std::vector<float> f(N * D);
  for (auto& x : f) x = n01(rng);
  RegionSet R(3, N);
  for (int p = 0; p < N; ++p) R.Set(p % 3, p);
  EXPECT_LT(MaxAbsDiff(GemPool(f, D, R, {1.0, GemNegatives::kSigned}), SegmentAveragePool(f, D, R)), 1e-12);
  // Non-negative features: p = 200 is within 3% of the per-dimension maximum (n^(-1/p) >= 0.985 for n <= 20).
  for (auto& x : f) x = std::abs(x);
  const auto big = GemPool(f, D, R, {200.0, GemNegatives::kClamp});
  for (int s = 0; s < 3; ++s)
    for (int d = 0; d < D; ++d) {
      double mx = 0;
      for (int p = s; p < N; p += 3) mx = std::max(mx, static_cast<double>(f[p * D + d]));
      EXPECT_NEAR(big[s * D + d], mx, 0.03 * mx) << s << " " << d;
    }
  EXPECT_THROW_WITH(GemPool(f, D, R, {0.5}), "aggregation_options.p = 0.5");
}

TEST(PoolingKernels, FactorisedEqualsNaiveOnRandomRegions) {
  std::mt19937 rng(11);
  std::normal_distribution<float> n01;
  std::bernoulli_distribution coin(0.3);
  const int N = 35, D = 9, S = 13;
  FeatureGrid g{"rand", 5, 7, D, std::vector<float>(N * D)};
  for (auto& x : g.data) x = n01(rng);
  const auto f = NormalizedPatchFeatures(g);
  RegionSet R(S, N);
  for (int s = 0; s < S - 1; ++s)  // the last region stays empty
    for (int p = 0; p < N; ++p)
      if (coin(rng)) R.Set(s, p);
  EXPECT_LT(MaxAbsDiff(SegmentAveragePool(f, D, R), SegmentAveragePoolNaive(f, D, R)), 1e-12);
  for (double p : {1.0, 3.0, 7.5})
    for (auto neg : {GemNegatives::kSigned, GemNegatives::kClamp})
      EXPECT_LT(MaxAbsDiff(GemPool(f, D, R, {p, neg}), GemPoolNaive(f, D, R, {p, neg})), 1e-10) << p;
}

TEST(SoftVlad, HandWorked3x3BothDefinitions) {
  // Unit centres e0, e1; T = ln 3, so a feature equal to e0 gets weights (3/4, 1/4), one equal to e1 (1/4, 3/4).
  const Vocabulary v = Vocabulary::FromCenters({1, 0, 0, 1}, 2, 2);
  const auto f = HandFeatures();
  const RegionSet R = Regions(9, {{0, 1}});
  SoftVladOptions o;
  o.temperature = std::log(3.0);
  // NetVLAD: block 0 = 3/4 (e0 - e0) + 1/4 (e1 - e0) = (-1/4, 1/4), block 1 = (1/4, -1/4): after both
  // normalisations (-1, 1, 1, -1) / 2.
  o.definition = SoftVladDefinition::kNetVlad;
  auto n = SoftVlad(f, v, R, o);
  const std::vector<double> net = {-0.5, 0.5, 0.5, -0.5};
  EXPECT_LT(MaxAbsDiff(n, net), 1e-7);
  // AnyLoc: block k = sum_q w_qk (2 x_q - (1, 1)); 2 e0 - (1,1) = (1, -1): block 0 = 3/4 (1,-1) + 1/4 (-1,1)
  // = (1/2, -1/2), block 1 = (-1/2, 1/2): (1, -1, -1, 1) / 2.
  o.definition = SoftVladDefinition::kAnyLoc;
  auto a = SoftVlad(f, v, R, o);
  const std::vector<double> any = {0.5, -0.5, -0.5, 0.5};
  EXPECT_LT(MaxAbsDiff(a, any), 1e-7);
  EXPECT_EQ(ParseSoftVladDefinition("netvlad"), SoftVladDefinition::kNetVlad);
  EXPECT_THROW_WITH(ParseSoftVladDefinition("hard"), "soft_definition = 'hard'", "anyloc or netvlad");
  o.temperature = 0;
  EXPECT_THROW_WITH(SoftVlad(f, v, R, o), "aggregation_options.temperature = 0");
}

TEST(SoftVlad, FactorisedEqualsNaiveAcrossChunks) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n01;
  std::bernoulli_distribution coin(0.4);
  const int C = 4, D = 6, N = 24, S = 70;  // S > one chunk of 32 regions
  std::vector<float> centres(C * D);
  for (auto& x : centres) x = 0.5f * n01(rng);
  const Vocabulary v = Vocabulary::FromCenters(centres, C, D);
  FeatureGrid g{"rand", 4, 6, D, std::vector<float>(N * D)};
  for (auto& x : g.data) x = n01(rng);
  const auto f = NormalizedPatchFeatures(g);
  RegionSet R(S, N);
  for (int s = 0; s < S; ++s)
    for (int p = 0; p < N; ++p)
      if (coin(rng)) R.Set(s, p);
  for (auto def : {SoftVladDefinition::kAnyLoc, SoftVladDefinition::kNetVlad})
    for (double t : {1.0, 10.0, 100.0}) {
      const SoftVladOptions o{t, def};
      EXPECT_LT(MaxAbsDiff(SoftVlad(f, v, R, o), SoftVladNaive(f, v, R, o)), 1e-10)
          << SoftVladDefinitionName(def) << " T=" << t;
    }
}

ImageMasks MakeMasks(int h, int w, const std::vector<std::vector<uint8_t>>& masks) {
  ImageMasks m;
  m.image = "img";
  m.height = h;
  m.width = w;
  for (size_t s = 0; s < masks.size(); ++s) {
    m.keys.push_back(std::to_string(s));
    m.bits.insert(m.bits.end(), masks[s].begin(), masks[s].end());
  }
  return m;
}

TEST(SapMask, HandWorked3x3) {
  // Grid 3x3, D = 2: column 0 is e0, columns 1-2 are e1. patch = 2 -> 6x6 pixels; column taps of pixel x are
  // x * 2/5 = 0, 0.4, 0.8, 1.2, ...: pixel columns 0 and 1 hold e0 and (0.6, 0.4)/|.| = (0.83205, 0.55470).
  // Tolerance 1e-7: the taps are float32 (0.4f), as in torch.
  FeatureGrid g{"img", 3, 3, 2, {}};
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 3; ++x) g.data.insert(g.data.end(), {x == 0 ? 1.0f : 0.0f, x == 0 ? 0.0f : 1.0f});
  // SAM masks 3x3 (each SAM pixel covers 2x2 pixels): A = SAM column 0, B = SAM column 1.
  const ImageMasks m = MakeMasks(3, 3, {{1, 0, 0, 1, 0, 0, 1, 0, 0}, {0, 1, 0, 0, 1, 0, 0, 1, 0}});
  SapMaskOptions opt;
  opt.patch = 2;
  const double a = 0.6 / std::sqrt(0.52), b = 0.4 / std::sqrt(0.52);       // pixel column 1
  const double c = 0.2 / std::sqrt(0.68), d = 0.8 / std::sqrt(0.68);       // pixel column 2 (tap 0.8)
  const auto v = SapMask(g, m, BoolMatrix::Identity(2), opt);
  EXPECT_NEAR(v[0], (1 + a) / 2, 1e-7);
  EXPECT_NEAR(v[1], b / 2, 1e-7);
  EXPECT_NEAR(v[2], c / 2, 1e-7);  // pixel columns 2 and 3 (tap 1.2 -> e1 exactly)
  EXPECT_NEAR(v[3], (d + 1) / 2, 1e-7);
  // Order 1 with A and B adjacent: the SuperSegment is the OR, pixel columns 0-3.
  BoolMatrix B(2);
  B.at(0, 0) = B.at(0, 1) = B.at(1, 1) = 1;
  const auto w = SapMask(g, m, B, opt);
  EXPECT_NEAR(w[0], (1 + a + c) / 4, 1e-7);
  EXPECT_NEAR(w[1], (b + d + 1) / 4, 1e-7);
  EXPECT_NEAR(w[2], v[2], 1e-12);
  EXPECT_NEAR(w[3], v[3], 1e-12);
}

TEST(SapMask, FactorisedEqualsNaiveOnRandomMasks) {
  std::mt19937 rng(17);
  std::normal_distribution<float> n01;
  std::bernoulli_distribution coin(0.35), edge(0.3);
  // (grid h, w, SAM h, w, patch): SAM at half the input size, not a divisor, and larger than the input.
  const int cases[][5] = {{4, 5, 28, 35, 14}, {3, 4, 17, 23, 14}, {2, 3, 9, 13, 4}, {5, 1, 6, 3, 3}};
  for (const auto& cs : cases) {
    const int h = cs[0], w = cs[1], Hs = cs[2], Ws = cs[3], D = 5, S = 6;
    FeatureGrid g{"img", h, w, D, std::vector<float>(h * w * D)};
    for (auto& x : g.data) x = n01(rng);
    std::vector<std::vector<uint8_t>> masks(S, std::vector<uint8_t>(Hs * Ws, 0));
    for (int s = 0; s < S - 1; ++s)  // the last mask stays empty
      for (auto& b : masks[s]) b = coin(rng);
    const ImageMasks m = MakeMasks(Hs, Ws, masks);
    BoolMatrix B = BoolMatrix::Identity(S);
    for (int s = 0; s < S; ++s)
      for (int u = 0; u < S; ++u)
        if (edge(rng)) B.at(s, u) = 1;
    SapMaskOptions opt;
    opt.patch = cs[4];
    const auto fast = SapMask(g, m, B, opt), naive = SapMaskNaive(g, m, B, opt);
    EXPECT_LT(MaxAbsDiff(fast, naive), 2e-6) << h << "x" << w << " SAM " << Hs << "x" << Ws;
  }
}

TEST(MasksToGridNearest, SamplesOnePixelPerPatch) {
  // 6x6 mask -> 3x3 grid samples pixels (2i, 2j): a mask on pixel (1, 1) only is empty on the grid, one on
  // (2, 4) lands in patch (1, 2).
  std::vector<uint8_t> a(36, 0), b(36, 0);
  a[1 * 6 + 1] = 1;
  b[2 * 6 + 4] = 1;
  const RegionSet R = MasksToGridNearest(MakeMasks(6, 6, {a, b}), 3, 3);
  EXPECT_EQ(R.RowCount(0), 0);
  EXPECT_EQ(R.RowCount(1), 1);
  EXPECT_TRUE(R.Get(1, 1 * 3 + 2));
}

}  // namespace
}  // namespace vpr
