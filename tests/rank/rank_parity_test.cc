// Ranking and recall parity with the original code on the reference fixture: from the reference's own faiss
// matches, the similarity-weighted ranking (max_seg_topk_wt_borda_Im), MaxSeg and max_seg_topk give the same
// top-5 lists and Recall@1..5, for orders 0-3 with and without PCA.
#include <gtest/gtest.h>

#include "eval/recall.h"
#include "rank/rank.h"
#include "reference_fixture.h"
#include "test_support.h"

namespace vpr {
namespace {

class RankParity : public ::testing::TestWithParam<std::string> {};

std::vector<std::vector<int64_t>> Top5(const std::vector<int64_t>& flat, size_t nq) {
  std::vector<std::vector<int64_t>> out(nq);
  for (size_t q = 0; q < nq; ++q)
    for (int j = 0; j < 5; ++j)
      if (flat[q * 5 + j] >= 0) out[q].push_back(flat[q * 5 + j]);
  return out;
}

TEST_P(RankParity, TopFiveAndRecallMatchTheReference) {
  const auto& fx = test::ReferenceFixture::Get();
  const std::string g = "retrieval/" + GetParam();
  SegmentMatches m;
  m.k = 50;
  m.labels = fx.out.ReadInt64s(g + "/faiss_I");
  m.distances = fx.out.ReadFloats(g + "/faiss_D");
  m.rows = static_cast<int64_t>(m.labels.size()) / 50;
  ASSERT_EQ(m.rows, fx.q_offsets.back());
  const size_t nq = fx.q_names.size();
  RankingOptions o;
  o.top_k = 5;
  RecallOptions ro;
  ro.ks = {1, 2, 3, 4, 5};

  const Ranking simw = RankImages(m, fx.q_offsets, fx.db_image, o);
  EXPECT_FLOAT_EQ(simw.sims_min, fx.out.ReadDoubleAttribute(g, "sims_min"));
  EXPECT_FLOAT_EQ(simw.sims_max, fx.out.ReadDoubleAttribute(g, "sims_max"));
  EXPECT_EQ(simw.images, Top5(fx.out.ReadInt64s(g + "/borda_top5"), nq));
  const auto ref_scores = fx.out.ReadDoubles(g + "/borda_top5_score");
  for (size_t q = 0; q < nq; ++q)
    for (size_t j = 0; j < simw.scores[q].size(); ++j) EXPECT_NEAR(simw.scores[q][j], ref_scores[q * 5 + j], 1e-9);
  const RecallResult r = ComputeRecall(simw.images, fx.positives, ro);
  const auto ref_recall = fx.out.ReadDoubles(g + "/borda_recall");
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(r.recall[k], ref_recall[k]) << "R@" << k + 1;
  EXPECT_EQ(r.denominator, 29);

  o.method = RankMethod::kMaxSeg;
  const Ranking maxseg = RankImages(m, fx.q_offsets, fx.db_image, o);
  EXPECT_EQ(maxseg.images, Top5(fx.out.ReadInt64s(g + "/maxseg_top5"), nq));
  const auto ref_ms = fx.out.ReadDoubles(g + "/maxseg_recall");
  const RecallResult rm = ComputeRecall(maxseg.images, fx.positives, ro);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(rm.recall[k], ref_ms[k]) << "MaxSeg R@" << k + 1;

  o.method = RankMethod::kCount;
  const Ranking count = RankImages(m, fx.q_offsets, fx.db_image, o);
  EXPECT_EQ(count.images, Top5(fx.out.ReadInt64s(g + "/maxseg_topk_top5"), nq));
}

INSTANTIATE_TEST_SUITE_P(Fixture, RankParity,
                         ::testing::Values("o0_nopca", "o0_pca", "o1_nopca", "o1_pca", "o2_nopca", "o2_pca",
                                           "o3_nopca", "o3_pca"));

}  // namespace
}  // namespace vpr
