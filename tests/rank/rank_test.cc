#include "rank/rank.h"

#include <gtest/gtest.h>

#include <numeric>

#include "test_support.h"

namespace vpr {
namespace {

// Two query images; database segments 0-1 belong to image 0, 2-3 to image 1, 4 to image 2.
const std::vector<int64_t> kDbImage = {0, 0, 1, 1, 2};

SegmentMatches Matches(std::vector<int64_t> labels, std::vector<float> d, int k) {
  SegmentMatches m;
  m.k = k;
  m.rows = static_cast<int64_t>(labels.size()) / k;
  m.labels = std::move(labels);
  m.distances = std::move(d);
  return m;
}

TEST(RankImages, SimilarityWeightedHandChecked) {
  // One query image with two segments, K' = 2. Similarities 2 - d: seg0 -> (1.5 img1, 1.0 img0),
  // seg1 -> (1.5 img0, 0.5 img2). Global min 0.5, max 1.5: weights (1, 0.5), (1, 0).
  // Scores: img1 = 1, img0 = 0.5 + 1 = 1.5, img2 = 0  -> ranking 0, 1, 2.
  const SegmentMatches m = Matches({2, 0, 1, 4}, {0.5f, 1.0f, 0.5f, 1.5f}, 2);
  RankingOptions o;
  o.segments_per_query = 2;
  o.top_k = 5;
  const Ranking r = RankImages(m, {0, 2}, kDbImage, o);
  ASSERT_EQ(r.images.size(), 1u);
  EXPECT_EQ(r.images[0], (std::vector<int64_t>{0, 1, 2}));
  EXPECT_DOUBLE_EQ(r.scores[0][0], 1.5);
  EXPECT_DOUBLE_EQ(r.scores[0][1], 1.0);
  EXPECT_DOUBLE_EQ(r.sims_min, 0.5);
  EXPECT_DOUBLE_EQ(r.sims_max, 1.5);
}

TEST(RankImages, EqualScoresKeepFirstInsertionOrder) {
  // Rank-major insertion: rank 0 of seg0 (img1), rank 0 of seg1 (img0), ... Equal totals keep that order.
  const SegmentMatches m = Matches({2, 0, 0, 2}, {1.0f, 1.0f, 1.0f, 1.0f}, 2);
  RankingOptions o;
  o.segments_per_query = 2;
  const Ranking r = RankImages(m, {0, 2}, kDbImage, o);
  EXPECT_EQ(r.images[0], (std::vector<int64_t>{1, 0}));
}

TEST(RankImages, GlobalVersusPerQueryNormalisation) {
  // Query A's similarities are all low; with global min-max its weights are small, per-query they span [0,1].
  const SegmentMatches m = Matches({0, 2, 4, 0}, {1.9f, 1.95f, 0.1f, 1.0f}, 2);
  RankingOptions o;
  o.segments_per_query = 2;
  const Ranking g = RankImages(m, {0, 1, 2}, kDbImage, o);
  o.normalization = SimNormalization::kQuery;
  const Ranking q = RankImages(m, {0, 1, 2}, kDbImage, o);
  EXPECT_NEAR(g.scores[0][0], (0.1 - 0.05) / (1.9 - 0.05), 1e-6);  // img0, sim 0.1
  EXPECT_NEAR(q.scores[0][0], 1.0, 1e-6);                           // per query: best of the block = 1
  EXPECT_EQ(q.images[0], (std::vector<int64_t>{0, 1}));
}

TEST(RankImages, MaxSegVotesTopOneMatches) {
  // Three query segments: top-1 images 1, 1, 0 -> votes img1 = 2, img0 = 1.
  const SegmentMatches m = Matches({2, 0, 3, 0, 0, 2}, {0, 1, 0, 1, 0, 1}, 2);
  RankingOptions o;
  o.method = RankMethod::kMaxSeg;
  o.segments_per_query = 2;
  const Ranking r = RankImages(m, {0, 3}, kDbImage, o);
  EXPECT_EQ(r.images[0], (std::vector<int64_t>{1, 0}));
  EXPECT_EQ(r.scores[0], (std::vector<double>{2, 1}));
  o.method = RankMethod::kCount;  // all K' matches: img1 3 votes (2, 3, 2), img0 3 votes (0, 0, 0) -> tie
  const Ranking c = RankImages(m, {0, 3}, kDbImage, o);
  EXPECT_EQ(c.images[0], (std::vector<int64_t>{1, 0}));  // numpy: higher index first on ties
  o.ties = TieOrder::kIndex;
  EXPECT_EQ(RankImages(m, {0, 3}, kDbImage, o).images[0], (std::vector<int64_t>{0, 1}));
}

TEST(RankImages, MaxSimOrdersByBestSimilarity) {
  const SegmentMatches m = Matches({4, 0, 2, 1}, {0.2f, 0.5f, 0.1f, 1.0f}, 2);
  RankingOptions o;
  o.method = RankMethod::kMaxSim;
  o.segments_per_query = 2;
  const Ranking r = RankImages(m, {0, 2}, kDbImage, o);
  EXPECT_EQ(r.images[0], (std::vector<int64_t>{1, 2, 0}));  // best sims 1.9, 1.8, 1.5
}

TEST(RankImages, PaddingAndEmptyQueries) {
  // Second query image has no segments; -1 labels (fewer database segments than k) are ignored.
  const SegmentMatches m = Matches({4, -1}, {0.5f, 3.4e38f}, 2);
  RankingOptions o;
  o.segments_per_query = 2;
  const Ranking r = RankImages(m, {0, 1, 1}, kDbImage, o);
  EXPECT_EQ(r.images[0], (std::vector<int64_t>{2}));
  EXPECT_TRUE(r.images[1].empty());
}

TEST(RankImages, BadOptionsAreErrors) {
  EXPECT_THROW_WITH(ParseEnum<RankMethod>("borda", "ranking.method"), "ranking.method", "borda", "maxsim");
  RankingOptions o;
  o.segments_per_query = 60;
  EXPECT_THROW_WITH(RankImages(Matches({0}, {0.f}, 1), {0, 1}, kDbImage, o), "segments_per_query = 60", "k = 1");
}

TEST(NumpyArgsort, SmallInputsAreStable) {
  // <= 16 elements: insertion sort, equal keys keep ascending index.
  EXPECT_EQ(NumpyArgsort({3, 1, 3, 1, 2}), (std::vector<int64_t>{1, 3, 4, 0, 2}));
}

TEST(NumpyArgsort, LargeInputsFollowNumpysIntrosort) {
  // Expected output printed by numpy 1.24.2: np.argsort(np.array([i % 3 for i in range(20)])).
  std::vector<int64_t> v(20);
  for (int i = 0; i < 20; ++i) v[i] = i % 3;
  const std::vector<int64_t> expected = {0, 15, 12, 18, 6, 9, 3, 4, 7, 10, 13, 1, 16, 19, 8, 11, 2, 14, 17, 5};
  EXPECT_EQ(NumpyArgsort(v), expected);
  // Sorted order is always right.
  std::vector<int64_t> w(200);
  for (int i = 0; i < 200; ++i) w[i] = (i * 7919) % 13;
  const auto idx = NumpyArgsort(w);
  for (size_t i = 1; i < idx.size(); ++i) EXPECT_LE(w[idx[i - 1]], w[idx[i]]);
}

}  // namespace
}  // namespace vpr
