// Vocabulary building (aggregate/vocab_build.h): synthetic clusters with known centres are recovered, the map
// sampling rule picks the documented rows, c_centers.pt round-trips, and the result is seeded and
// thread-count independent.
#include "aggregate/vocab_build.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <random>

#include "io/caches.h"
#include "test_support.h"

namespace vpr {
namespace {

constexpr int kD = 8, kH = 3, kW = 4, kClusters = 4;

// Unit centre k: +e_{2k} + e_{2k+1}, normalised (mutually orthogonal).
std::vector<float> TrueCentres() {
  std::vector<float> c(kClusters * kD, 0.f);
  for (int k = 0; k < kClusters; ++k) c[k * kD + 2 * k] = c[k * kD + 2 * k + 1] = static_cast<float>(1 / std::sqrt(2.0));
  return c;
}

// `images` images of a 3x4 grid; patch p of image i belongs to cluster (i + p) % 4, plus noise 0.05, scaled by
// a random norm (the builder normalises).
VocabularySource Src(const fs::path& file, int step = 1, bool map_rule = false) {
  VocabularySource s;
  s.features = file;
  s.image_step = step;
  s.map_rule = map_rule;
  return s;
}

fs::path WriteClusters(const fs::path& dir, int images) {
  const fs::path file = dir / "toy_r_dino_56.h5";
  FeatureCacheWriter w(file);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 0.05f);
  std::uniform_real_distribution<float> scale(0.5f, 2.f);
  const auto c = TrueCentres();
  for (int i = 0; i < images; ++i) {
    std::vector<float> f(kH * kW * kD);
    for (int p = 0; p < kH * kW; ++p) {
      const int k = (i + p) % kClusters;
      const float s = scale(rng);
      for (int d = 0; d < kD; ++d) f[p * kD + d] = s * (c[k * kD + d] + noise(rng));
    }
    w.Add(fmt::format("img{:03d}.jpg", i), kH, kW, kD, f.data());
  }
  w.Close();
  return file;
}

TEST(VocabularyBuild, RecoversKnownCentresAndRoundTripsThroughCCentersPt) {
  const fs::path dir = test::TempDir();
  const fs::path file = WriteClusters(dir, 25);
  VocabularyBuildOptions o;
  o.clusters = kClusters;
  o.iterations = 20;
  o.seed = 1;
  o.threads = 1;
  KMeansResult fit;
  const Vocabulary v = BuildVocabulary({Src(file)}, o, &fit);
  ASSERT_EQ(v.num_clusters, kClusters);
  ASSERT_EQ(v.dim, kD);
  const auto truth = TrueCentres();
  for (int t = 0; t < kClusters; ++t) {
    double best = -1;
    for (int k = 0; k < kClusters; ++k) {
      double dot = 0;
      for (int d = 0; d < kD; ++d) dot += static_cast<double>(truth[t * kD + d]) * v.normalized[k * kD + d];
      best = std::max(best, dot);
    }
    EXPECT_GT(best, 0.995) << "true centre " << t;
  }
  for (int64_t s : fit.sizes) EXPECT_EQ(s, 75);  // 25 images x 12 patches, 3 per cluster and image
  // Mean of unit vectors around a centre: norm just below 1 (the reference's centres are not unit norm).
  for (int k = 0; k < kClusters; ++k) {
    double n = 0;
    for (int d = 0; d < kD; ++d) n += v.centers[k * kD + d] * v.centers[k * kD + d];
    EXPECT_LT(std::sqrt(n), 1.0);
    EXPECT_GT(std::sqrt(n), 0.98);
  }
  const fs::path pt = dir / "cache" / "c_centers.pt";
  SaveVocabulary(v, pt);
  const Vocabulary back = Vocabulary::Load(pt);
  EXPECT_EQ(back.centers, v.centers);
  EXPECT_EQ(back.num_clusters, kClusters);
  // Seeded and independent of the thread count.
  o.threads = 2;
  EXPECT_EQ(BuildVocabulary({Src(file)}, o).centers, v.centers);
}

TEST(VocabularyBuild, MapRuleStepAndSampleSelectTheDocumentedRows) {
  const fs::path file = WriteClusters(test::TempDir(), 25);
  VocabularyBuildOptions o;
  EXPECT_EQ(CollectVocabularyRows({Src(file)}, o).count(), 25 * 12);
  const VocabularySource map = Src(file, 1, true);
  EXPECT_EQ(CollectVocabularyRows({map}, o).count(), 25 * 12);  // <= 2000 images: every patch
  o.map_image_threshold = 10;  // 25 > 10: floor(0.3 * 25) = 7 images, [::2, ::2] of 3x4 = 2x2
  const VocabularyRows r = CollectVocabularyRows({map}, o);
  EXPECT_EQ(r.images, 7);
  EXPECT_EQ(r.count(), 7 * 4);
  for (int64_t i = 0; i < r.count(); ++i) {
    double n = 0;
    for (int d = 0; d < kD; ++d) n += r.rows[i * kD + d] * r.rows[i * kD + d];
    EXPECT_NEAR(n, 1.0, 1e-5);
  }
  VocabularyBuildOptions p;
  EXPECT_EQ(CollectVocabularyRows({Src(file, 2)}, p).count(), 13 * 12);  // every 2nd image
  // Two sources (a domain vocabulary), then a seeded sample of 50 rows.
  p.max_samples = 50;
  const auto a = CollectVocabularyRows({Src(file), Src(file, 4)}, p);
  EXPECT_EQ(a.count(), 50);
  EXPECT_EQ(a.rows, CollectVocabularyRows({Src(file), Src(file, 4)}, p).rows);
  p.clusters = 0;
  EXPECT_THROW_WITH(CollectVocabularyRows({Src(file)}, p), "vocabulary clusters = 0");
}

}  // namespace
}  // namespace vpr
