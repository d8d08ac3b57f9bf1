// Unit tests of the synthetic-world pieces: options, random streams, centroids, the Delaunay screening,
// cosine k-means.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "synth/kmeans.h"
#include "synth/masks.h"
#include "synth/options.h"
#include "synth/rng.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr::synth {
namespace {

TEST(SynthOptions, PresetsAreValidAndHaveTheDocumentedShapes) {
  for (const auto& name : SynthOptions::PresetNames()) EXPECT_NO_THROW(SynthOptions::Preset(name).Check()) << name;
  const SynthOptions t = SynthOptions::Preset("tiny");
  EXPECT_EQ(t.GridH(), 12);
  EXPECT_EQ(t.GridW(), 16);
  EXPECT_EQ(t.SamWidth(), 112);
  EXPECT_EQ(t.SamHeight(), 84);
  EXPECT_EQ(t.DatasetName(), "synthtiny");
  const SynthOptions p = SynthOptions::Preset("pitts30k");
  EXPECT_EQ(p.GridH(), 34);  // 480 // 14
  EXPECT_EQ(p.GridW(), 45);  // 640 // 14
  EXPECT_EQ(p.SamWidth(), 320);
  EXPECT_EQ(p.SamHeight(), 240);
  EXPECT_EQ(p.dim, 1536);
}

TEST(SynthOptions, CheckNamesTheKeyAndTheValue) {
  EXPECT_THROW_WITH(SynthOptions::Preset("huge"), "unknown synth preset 'huge'", "tiny", "pitts30k");
  SynthOptions o = SynthOptions::Preset("tiny");
  o.dim = 0;
  EXPECT_THROW_WITH(o.Check(), "dim = 0");
  o = SynthOptions::Preset("tiny");
  o.db = 3;
  EXPECT_THROW_WITH(o.Check(), "db = 3", "--no-edge-cases");
  o.edge_cases = false;
  EXPECT_NO_THROW(o.Check());
  o.name = "bad@name";
  EXPECT_THROW_WITH(o.Check(), "name = 'bad@name'");
  o = SynthOptions::Preset("tiny");
  o.p_drop = 1.5;
  EXPECT_THROW_WITH(o.Check(), "p_drop = 1.5");
  o = SynthOptions::Preset("tiny");
  o.queries_without_positives = 30;
  EXPECT_THROW_WITH(o.Check(), "queries_without_positives = 30");
}

TEST(SynthOptions, AutomaticQueriesWithoutPositives) {
  SynthOptions o;
  o.queries = 30;
  EXPECT_EQ(o.NumWithoutPositives(), 1);
  o.queries = 4;
  EXPECT_EQ(o.NumWithoutPositives(), 0);
  o.queries = 90;
  EXPECT_EQ(o.NumWithoutPositives(), 3);
  o.queries_without_positives = 0;
  EXPECT_EQ(o.NumWithoutPositives(), 0);
}

TEST(SynthRng, StreamsAreReproducibleAndIndependent) {
  Rng a(7, "x", 1, 2, 3), b(7, "x", 1, 2, 3);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.Next(), b.Next());
  // Any change of seed, tag or index gives another stream.
  const std::set<uint64_t> seeds = {StreamSeed(7, "x", 1, 2, 3), StreamSeed(8, "x", 1, 2, 3), StreamSeed(7, "y", 1, 2, 3),
                                    StreamSeed(7, "x", 2, 1, 3), StreamSeed(7, "x", 1, 2, 4), StreamSeed(7, "x", 0, 0, 0)};
  EXPECT_EQ(seeds.size(), 6u);
  // mt19937_64 is fully specified by the standard: its 10000th output for the default seed is fixed.
  Rng d(5489u);
  uint64_t v = 0;
  for (int i = 0; i < 10000; ++i) v = d.Next();
  EXPECT_EQ(v, 9981545732273789042ULL);
}

TEST(SynthRng, NormalAndUniformMoments) {
  Rng r(1, "moments");
  const int n = 200000;
  double s = 0, s2 = 0, u = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    s += x;
    s2 += x * x;
    u += r.Uniform();
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.02);
  EXPECT_NEAR(u / n, 0.5, 0.005);
  std::vector<int> hist(5, 0);
  for (int i = 0; i < 50000; ++i) ++hist[r.Index(5)];
  for (int h : hist) EXPECT_NEAR(h, 10000, 400);
  const auto sample = r.Sample(100, 30);
  ASSERT_EQ(sample.size(), 30u);
  EXPECT_TRUE(std::is_sorted(sample.begin(), sample.end()));
  EXPECT_EQ(std::set<uint64_t>(sample.begin(), sample.end()).size(), 30u);
  EXPECT_LT(sample.back(), 100u);
  EXPECT_EQ(r.Sample(4, 4), (std::vector<uint64_t>{0, 1, 2, 3}));
}

TEST(SynthMasks, CentroidsAreMeanColumnAndRow) {
  // 4 x 6 image; mask 0 = rows 1-2, cols 1-4 (centroid (2.5, 1.5)); mask 1 = single pixel (5, 3).
  std::vector<uint8_t> bits(2 * 24, 0);
  for (int r = 1; r <= 2; ++r)
    for (int c = 1; c <= 4; ++c) bits[r * 6 + c] = 1;
  bits[24 + 3 * 6 + 5] = 1;
  const auto c = MaskCentroids(bits.data(), 2, 4, 6);
  EXPECT_EQ(c[0][0], 2.5);
  EXPECT_EQ(c[0][1], 1.5);
  EXPECT_EQ(c[1][0], 5.0);
  EXPECT_EQ(c[1][1], 3.0);
}

TEST(SynthMasks, DelaunayScreening) {
  using P = std::vector<std::array<double, 2>>;
  // Four co-circular points with an empty circle: the diagonal is ambiguous.
  EXPECT_TRUE(DelaunayDegenerate(P{{0, 0}, {10, 0}, {10, 10}, {0, 10}}));
  // The same square with its centre: the circle holds a point, the triangulation (a fan) is unique.
  EXPECT_FALSE(DelaunayDegenerate(P{{0, 0}, {10, 0}, {10, 10}, {0, 10}, {5, 5}}));
  // Three collinear points on the hull.
  EXPECT_TRUE(DelaunayDegenerate(P{{0, 0}, {5, 0}, {10, 0}, {4, 7}}));
  // Collinear but inside the hull: harmless.
  EXPECT_FALSE(DelaunayDegenerate(P{{-20, -17}, {23, -19}, {1, 21}, {0, 0}, {1, 1}, {2, 2}}));
  // All collinear (the reference crashes on these).
  EXPECT_TRUE(DelaunayDegenerate(P{{0, 0}, {1, 1}, {2, 2}, {3, 3}}));
  // A generic configuration.
  EXPECT_FALSE(DelaunayDegenerate(P{{0.3, 0.1}, {5.2, 1.7}, {2.9, 6.1}, {8.8, 4.4}, {1.1, 9.3}}));
  // Near co-circular within 1e-9 of the extent: flagged; 1e-3 off: not.
  const double e = std::sqrt(50.0);
  EXPECT_TRUE(DelaunayDegenerate(P{{5 + e, 5}, {5, 5 + e}, {5 - e, 5}, {5, 5 - e * (1 + 1e-9)}}));
  EXPECT_FALSE(DelaunayDegenerate(P{{5 + e, 5}, {5, 5 + e}, {5 - e, 5}, {5, 5 - e * (1 + 1e-3)}}));
}

TEST(SynthKMeans, RecoversSeparatedClustersDeterministically) {
  // Three tight groups of unit vectors around the axes of R^3 (sizes 30, 20, 10).
  std::vector<float> x;
  Rng r(3, "kmeans-test");
  const int sizes[3] = {30, 20, 10};
  for (int g = 0; g < 3; ++g)
    for (int i = 0; i < sizes[g]; ++i) {
      float v[3] = {0, 0, 0};
      v[g] = 1;
      for (float& c : v) c += static_cast<float>(0.05 * r.Normal());
      const float n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      for (float c : v) x.push_back(c / n);
    }
  const KMeansResult a = CosineKMeans(x.data(), 60, 3, 3, 10, 42, 1);
  const KMeansResult b = CosineKMeans(x.data(), 60, 3, 3, 10, 42, 3);
  EXPECT_EQ(a.centres, b.centres);
  std::vector<int64_t> sizes_found = a.sizes;
  std::sort(sizes_found.begin(), sizes_found.end());
  EXPECT_EQ(sizes_found, (std::vector<int64_t>{10, 20, 30}));
  for (int c = 0; c < 3; ++c) {
    const float* v = a.centres.data() + 3 * c;
    const float n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    EXPECT_GT(n, 0.95f);  // means of tight groups: a little below 1
    EXPECT_LT(n, 1.0f);
  }
  // Labels and margins of the exact centres.
  std::vector<float> margin;
  const float centres[6] = {1, 0, 0, 0, 2, 0};  // second centre not unit: cosine ignores the norm
  const float pts[6] = {0.8f, 0.6f, 0, 0.6f, 0.8f, 0};
  const auto labels = CosineAssign(pts, 2, 3, centres, 2, 1, &margin);
  EXPECT_EQ(labels, (std::vector<int>{0, 1}));
  EXPECT_NEAR(margin[0], 0.2f, 1e-6);
  EXPECT_NEAR(margin[1], 0.2f, 1e-6);
}

TEST(SynthKMeans, EmptyClustersAreReseeded) {
  // Two distinct points, each repeated, and k = 2 with both initial centres possibly on the same point:
  // every cluster ends up non-empty.
  std::vector<float> x;
  for (int i = 0; i < 10; ++i) x.insert(x.end(), {1.f, 0.f});
  x.insert(x.end(), {0.f, 1.f});
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const KMeansResult k = CosineKMeans(x.data(), 11, 2, 2, 3, seed, 1);
    EXPECT_EQ(std::min(k.sizes[0], k.sizes[1]), 1) << "seed " << seed;
  }
}

}  // namespace
}  // namespace vpr::synth
