// End-to-end parity with the original SegVLAD code on the reference fixture (SPEC section 5): the whole
// pipeline, run by RunPipeline on the original cache files, gives the reference's descriptors (1e-5 without
// PCA, 1e-4 with the reference PCA parameters), top-50 segment matches (up to swaps between exactly equal
// distances), top-5 image rankings and Recall@1..5, for orders 0-3 with and without PCA, MaxSeg and the
// AnyLoc global baseline.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "experiment/pipeline.h"
#include "io/sklearn_pca.h"
#include "pca_sample_support.h"
#include "reference_fixture.h"
#include "test_support.h"

namespace vpr {
namespace {

Dataset FixtureDataset() {
  const auto& fx = test::ReferenceFixture::Get();
  Dataset ds;
  ds.name = "synthdev";
  ds.adapter = "fixture";
  ds.root = fx.inputs / "synthdev";
  ds.db_images = fx.db_names;
  ds.q_images = fx.q_names;
  ds.gt.positives = fx.positives;
  ds.gt.junk.assign(fx.positives.size(), {});
  ds.gt.rule = "utm-radius";
  ds.gt.radius = 25;
  ds.image_width = fx.image_w;
  ds.image_height = fx.image_h;
  ds.sam_width = fx.sam_w;
  ds.sam_height = fx.sam_h;
  CacheFiles& c = ds.caches["dinov2_vitg14"];
  c.db_masks = fx.db_masks;
  c.q_masks = fx.q_masks;
  c.db_features = fx.db_features;
  c.q_features = fx.q_features;
  return ds;
}

// The reference's fitted PCA parameters of order o, written as a scikit-learn pickle.
fs::path ReferencePcaPickle(int order, const fs::path& dir) {
  const fs::path path = dir / ("synthdev_r_fitted_pca_model_order" + std::to_string(order) + ".pkl");
  SaveSklearnPca(path, test::ReferenceFixture::Get().Pca(order));
  return path;
}

// Top-50 labels equal to the reference's, except permutations inside runs of exactly equal reference distances.
void ExpectSameMatches(const SegmentMatches& m, const std::vector<int64_t>& ref_i, const std::vector<float>& ref_d,
                       double dist_tol, const std::string& what) {
  const int64_t rows = static_cast<int64_t>(ref_i.size()) / 50;
  ASSERT_EQ(m.rows, rows) << what;
  int64_t bad_rows = 0;
  double worst = 0;
  for (int64_t r = 0; r < rows; ++r) {
    bool row_ok = true;
    for (int j = 0; j < 50;) {
      int e = j + 1;
      while (e < 50 && ref_d[r * 50 + e] == ref_d[r * 50 + j]) ++e;
      std::multiset<int64_t> a, b;
      for (int t = j; t < e; ++t) {
        a.insert(ref_i[r * 50 + t]);
        b.insert(m.labels[r * m.k + t]);
        worst = std::max(worst, static_cast<double>(std::abs(m.distances[r * m.k + t] - ref_d[r * 50 + t])));
      }
      // A tie group cut by the 50 boundary may hold other members of the same tie.
      if (a != b && e < 50) row_ok = false;
      j = e;
    }
    bad_rows += !row_ok;
  }
  EXPECT_EQ(bad_rows, 0) << what << ": query segments whose top-50 differ beyond exact ties";
  EXPECT_LT(worst, dist_tol) << what << ": max |distance - faiss_D|";
}

struct Case {
  int order;
  bool pca;
  const char* precision = "float64";  // PCA transform arithmetic
};

class PipelineParity : public ::testing::TestWithParam<Case> {};

TEST_P(PipelineParity, MatchesTheReference) {
  const auto [order, use_pca, precision] = GetParam();
  const auto& fx = test::ReferenceFixture::Get();
  const fs::path tmp = test::TempDir();
  PipelineConfig cfg;
  cfg.vocabulary = fx.vocabulary.string();
  cfg.regions.order = order;
  cfg.pca.enabled = use_pca;
  if (use_pca) {
    cfg.pca.model = ReferencePcaPickle(order, tmp).string();
    cfg.pca.fit.n_components = 32;  // the reference fixture's PCA (NCOMP = 32)
    cfg.pca.precision = ParseEnum<PcaPrecision>(precision, "pca.precision");
  }
  cfg.eval.recall_at = {1, 2, 3, 4, 5};
  cfg.ranking.top_k = 5;
  RunOptions opt;
  opt.threads = 2;
  const RunOutput out = RunPipeline(FixtureDataset(), cfg, DatasetContext{}, opt);
  const std::string o = "o" + std::to_string(order);
  const std::string run = "retrieval/" + o + (use_pca ? "_pca" : "_nopca");

  // Descriptors.
  const auto ref_db = use_pca ? fx.out.ReadDoubles("pca/" + o + "/db_proj_l2") : std::vector<double>();
  const auto ref_db32 = use_pca ? std::vector<float>() : fx.out.ReadFloats("vlad/" + o + "/db");
  const auto ref_q = use_pca ? fx.out.ReadDoubles("pca/" + o + "/q_proj_l2") : std::vector<double>();
  const auto ref_q32 = use_pca ? std::vector<float>() : fx.out.ReadFloats("vlad/" + o + "/q");
  ASSERT_EQ(out.db.segments(), 533);
  ASSERT_EQ(out.q.segments(), 382);
  double worst = 0;
  for (size_t i = 0; i < out.db.data.size(); ++i)
    worst = std::max(worst, std::abs(out.db.data[i] - (use_pca ? ref_db[i] : ref_db32[i])));
  for (size_t i = 0; i < out.q.data.size(); ++i)
    worst = std::max(worst, std::abs(out.q.data[i] - (use_pca ? ref_q[i] : ref_q32[i])));
  EXPECT_LT(worst, use_pca ? 1e-4 : 1e-5) << run << " descriptors";

  // Segment matches (exact up to ties with the reference's float64 arithmetic; the float32 transform may
  // reorder near-ties, so only its rankings and recall are compared), image rankings, recall.
  if (std::string(precision) == "float64")
    ExpectSameMatches(out.matches, fx.out.ReadInt64s(run + "/faiss_I"), fx.out.ReadFloats(run + "/faiss_D"), 1e-5, run);
  const auto ref_top5 = fx.out.ReadInt64s(run + "/borda_top5");
  for (size_t q = 0; q < fx.q_names.size(); ++q) {
    std::vector<int64_t> ref;
    for (int j = 0; j < 5; ++j)
      if (ref_top5[q * 5 + j] >= 0) ref.push_back(ref_top5[q * 5 + j]);
    EXPECT_EQ(out.ranking.images[q], ref) << run << " query " << q;
  }
  const auto ref_recall = fx.out.ReadDoubles(run + "/borda_recall");
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(out.recall.recall[k], ref_recall[k]) << run << " R@" << k + 1;
  EXPECT_EQ(out.result["recall_denominator"], 29);
  EXPECT_EQ(out.result["config"], cfg.CanonicalString());
}

INSTANTIATE_TEST_SUITE_P(Fixture, PipelineParity,
                         ::testing::Values(Case{0, false}, Case{1, false}, Case{2, false}, Case{3, false},
                                           Case{0, true}, Case{1, true}, Case{2, true}, Case{3, true},
                                           Case{0, true, "float32"}, Case{1, true, "float32"},
                                           Case{2, true, "float32"}, Case{3, true, "float32"}),
                         [](const auto& info) {
                           return "o" + std::to_string(info.param.order) +
                                  (info.param.pca ? std::string("_pca_") + info.param.precision : "_nopca");
                         });

TEST(PipelineParity, MaxSegRanking) {
  const auto& fx = test::ReferenceFixture::Get();
  PipelineConfig cfg;
  cfg.vocabulary = fx.vocabulary.string();
  cfg.regions.order = 1;
  cfg.pca.enabled = false;
  cfg.ranking.method = RankMethod::kMaxSeg;
  cfg.ranking.top_k = 5;
  cfg.eval.recall_at = {1, 2, 3, 4, 5};
  const RunOutput out = RunPipeline(FixtureDataset(), cfg, DatasetContext{}, RunOptions{});
  const auto ref = fx.out.ReadDoubles("retrieval/o1_nopca/maxseg_recall");
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(out.recall.recall[k], ref[k]) << "MaxSeg R@" << k + 1;
}

TEST(PipelineParity, GlobalAnyLocBaseline) {
  const auto& fx = test::ReferenceFixture::Get();
  PipelineConfig cfg;
  cfg.vocabulary = fx.vocabulary.string();
  cfg.regions.source = RegionSourceKind::kGlobal;
  cfg.regions.order = 0;
  cfg.pca.enabled = false;
  cfg.ranking.top_k = 5;
  cfg.eval.recall_at = {1, 2, 3, 4, 5};
  const RunOutput out = RunPipeline(FixtureDataset(), cfg, DatasetContext{}, RunOptions{});
  ASSERT_EQ(out.db.segments(), 40);
  const auto ref_db = fx.out.ReadFloats("retrieval/global_anyloc/db_vlad_l2");
  double worst = 0;
  for (size_t i = 0; i < out.db.data.size(); ++i) worst = std::max(worst, double(std::abs(out.db.data[i] - ref_db[i])));
  EXPECT_LT(worst, 1e-5);
  const auto ref_top5 = fx.out.ReadInt64s("retrieval/global_anyloc/top5");
  for (size_t q = 0; q < fx.q_names.size(); ++q)
    EXPECT_EQ(out.ranking.images[q], std::vector<int64_t>(ref_top5.begin() + 5 * q, ref_top5.begin() + 5 * q + 5))
        << "query " << q;
  const auto ref = fx.out.ReadDoubles("retrieval/global_anyloc/recall");
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(out.recall.recall[k], ref[k]) << "AnyLoc R@" << k + 1;
}

// pca.factorised (the default) against the direct VLAD-then-PCA path on the fixture, with the reference's
// PCA and with one fitted here: float64 descriptors within 1e-6 and identical matches, rankings and recall;
// float32 within 1e-4 of the direct float64 path; the same numbers at 1 and 2 threads.
TEST(FactorisedProjection, EqualsTheDirectOne) {
  const auto& fx = test::ReferenceFixture::Get();
  const fs::path tmp = test::TempDir();
  for (int order : {1, 3}) {
    for (bool fitted : {false, true}) {
      SCOPED_TRACE(fmt::format("order {}, {} PCA", order, fitted ? "fitted" : "reference"));
      PipelineConfig cfg;
      cfg.vocabulary = fx.vocabulary.string();
      cfg.regions.order = order;
      cfg.pca.fit.n_components = 32;
      if (!fitted) cfg.pca.model = ReferencePcaPickle(order, tmp).string();
      cfg.eval.recall_at = {1, 2, 3, 4, 5};
      auto run = [&](bool factorised, PcaPrecision precision, int threads) {
        PipelineConfig c = cfg;
        c.pca.factorised = factorised;
        c.pca.precision = precision;
        RunOptions opt;
        opt.threads = threads;
        return RunPipeline(FixtureDataset(), c, DatasetContext{}, opt);
      };
      const RunOutput direct = run(false, PcaPrecision::kFloat64, 2);
      const RunOutput fact = run(true, PcaPrecision::kFloat64, 2), fact1 = run(true, PcaPrecision::kFloat64, 1);
      const RunOutput fact32 = run(true, PcaPrecision::kFloat32, 2), fact32_1 = run(true, PcaPrecision::kFloat32, 1);
      auto worst = [](const SplitDescriptors& a, const SplitDescriptors& b) {
        EXPECT_EQ(a.data.size(), b.data.size());
        double w = 0;
        for (size_t i = 0; i < a.data.size() && i < b.data.size(); ++i)
          w = std::max(w, double(std::abs(a.data[i] - b.data[i])));
        return w;
      };
      EXPECT_LT(std::max(worst(fact.db, direct.db), worst(fact.q, direct.q)), 1e-6);
      EXPECT_LT(std::max(worst(fact32.db, direct.db), worst(fact32.q, direct.q)), 1e-4);
      // float64 agrees to far below float32 resolution; in float32 the two computations differ by rounding.
      const RunOutput direct32 = run(false, PcaPrecision::kFloat32, 2);
      EXPECT_NE(fact32.db.data, direct32.db.data) << "the factorised path is the one used";
      EXPECT_EQ(fact.matches.labels, direct.matches.labels);
      EXPECT_EQ(fact.ranking.images, direct.ranking.images);
      EXPECT_EQ(fact32.ranking.images, direct.ranking.images);
      for (int k = 0; k < 5; ++k) {
        EXPECT_DOUBLE_EQ(fact.recall.recall[k], direct.recall.recall[k]) << "R@" << k + 1;
        EXPECT_DOUBLE_EQ(fact32.recall.recall[k], direct.recall.recall[k]) << "R@" << k + 1;
      }
      EXPECT_EQ(fact.db.data, fact1.db.data) << "1 vs 2 threads";
      EXPECT_EQ(fact.q.data, fact1.q.data) << "1 vs 2 threads";
      EXPECT_EQ(fact32.db.data, fact32_1.db.data) << "1 vs 2 threads, float32";
      EXPECT_EQ(fact.result["config"], cfg.CanonicalString());
      PipelineConfig d = cfg;
      d.pca.factorised = false;
      EXPECT_NE(d.CanonicalString(), cfg.CanonicalString());
      EXPECT_EQ(PipelineConfig::FromCanonicalString(d.CanonicalString()), d.Normalized());
      EXPECT_EQ(d.PcaKey(), cfg.PcaKey()) << "the fit does not depend on the projection path";
    }
  }
}

// SPEC 1.4 below ratio 1 (200 of the 533 database segments): the pipeline aggregates only the sampled
// SuperSegments, and its fitted PCA is the one fitted on the rows picked from every image's full description.
TEST(PcaSample, SampledRowsOnlyFitTheSamePcaAsTheFullDescriptions) {
  const auto& fx = test::ReferenceFixture::Get();
  for (int order : {1, 3}) {
    SCOPED_TRACE(fmt::format("order {}", order));
    PipelineConfig cfg;
    cfg.vocabulary = fx.vocabulary.string();
    cfg.regions.order = order;
    cfg.pca.fit.n_components = 32;
    cfg.pca.max_samples = 200;
    test::ExpectPipelinePcaFromFullPath(FixtureDataset(), cfg, DatasetContext{}, test::TempDir());
  }
}

}  // namespace
}  // namespace vpr
