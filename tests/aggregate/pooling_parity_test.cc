// Parity of sap-mask, sap on the grid (nearest mask rule), gap and AnyLoc's soft VLAD with the reference code's
// outputs (fixture tests/data/segvlad-reference/dev-sap, copied from ../shared/fixtures; README items 1-5) on
// the inputs of the dev fixture: descriptors within 1e-5; sap_upsampled's faiss top-50, weighted-Borda top-5
// and Recall@1..5; gap's and soft VLAD's KDTree top-5 and Recall@1..5. sap_grid: descriptors on its non-NaN
// rows only (its NaN rows are our empty rows), no retrieval targets (README item 2).
#include <gtest/gtest.h>

#include <cmath>

#include "aggregate/pooling.h"
#include "aggregate/sap_mask.h"
#include "aggregate/soft_vlad.h"
#include "eval/recall.h"
#include "rank/rank.h"
#include "reference_fixture.h"
#include "search/flat_index.h"
#include "segments/grid_nearest.h"
#include "test_support.h"

namespace vpr {
namespace {

const h5::File& SapFixture() {
  static const h5::File f =
      h5::File::OpenRead(test::DataDir() / "segvlad-reference" / "dev-sap" / "sap_reference_outputs.h5");
  return f;
}

// First segment of each image from the segment -> image map.
std::vector<int64_t> Offsets(const std::vector<int64_t>& image_of, size_t images) {
  std::vector<int64_t> off(images + 1, 0);
  for (int64_t i : image_of) ++off[i + 1];
  for (size_t i = 0; i < images; ++i) off[i + 1] += off[i];
  return off;
}

std::vector<float> L2Rows(const std::vector<double>& x, int dim) {
  std::vector<float> f(x.begin(), x.end());
  NormalizeRowsF(f.data(), static_cast<int64_t>(f.size() / dim), dim);
  return f;
}

struct Split {
  std::vector<double> sap_up, sap_grid, gap, soft1, soft10;  // ours, concatenated over images
  std::vector<uint8_t> grid_empty;                           // per segment: our nearest-rule region is empty
};

Split Compute(const std::string& split) {
  const auto& fx = test::ReferenceFixture::Get();
  const Vocabulary vocab = Vocabulary::FromCenters(fx.out.ReadFloats("inputs/c_centers"), 32, fx.dim, "c_centers");
  const MaskCache masks(fx.masks(split));
  const FeatureCache feats(fx.features(split));
  Split r;
  for (const std::string& name : fx.names(split)) {
    const ImageMasks m = masks.Read(name, false, fx.sam_h, fx.sam_w);
    const FeatureGrid g = feats.Read(name, fx.grid_h, fx.grid_w, fx.dim);
    const std::vector<double> up = SapMask(g, m, BoolMatrix::Identity(static_cast<int>(m.count())));
    r.sap_up.insert(r.sap_up.end(), up.begin(), up.end());
    const std::vector<float> f = NormalizedPatchFeatures(g);
    const RegionSet M = MasksToGridNearest(m, g.h, g.w);
    const std::vector<double> sg = SegmentAveragePool(f, g.dim, M);
    r.sap_grid.insert(r.sap_grid.end(), sg.begin(), sg.end());
    for (int s = 0; s < M.rows(); ++s) r.grid_empty.push_back(M.RowCount(s) == 0);
    const std::vector<double> gp = GlobalAveragePool(f, g.dim);
    r.gap.insert(r.gap.end(), gp.begin(), gp.end());
    RegionSet all(1, g.h * g.w);
    for (int p = 0; p < g.h * g.w; ++p) all.Set(0, p);
    for (double t : {1.0, 10.0}) {
      const std::vector<double> v = SoftVlad(f, vocab, all, {t, SoftVladDefinition::kAnyLoc});
      auto& dst = t == 1.0 ? r.soft1 : r.soft10;
      dst.insert(dst.end(), v.begin(), v.end());
    }
  }
  return r;
}

const Split& Ours(const std::string& split) {
  static const Split db = Compute("db"), q = Compute("q");
  return split == "db" ? db : q;
}

double MaxDiff(const std::vector<double>& ours, const std::vector<float>& ref, int dim,
               const std::vector<uint8_t>* skip_rows = nullptr) {
  EXPECT_EQ(ours.size(), ref.size());
  double worst = 0;
  for (size_t i = 0; i < ours.size() && i < ref.size(); ++i) {
    if (skip_rows && (*skip_rows)[i / dim]) continue;
    worst = std::max(worst, std::abs(ours[i] - static_cast<double>(ref[i])));
  }
  return worst;
}

class PoolingParity : public ::testing::TestWithParam<std::string> {};

TEST_P(PoolingParity, DescriptorsMatchTheReference) {
  const std::string split = GetParam();
  const auto& ref = SapFixture();
  const auto& fx = test::ReferenceFixture::Get();
  EXPECT_EQ(ref.ReadStrings("inputs/" + split + "_names"), fx.names(split));
  const Split& o = Ours(split);
  const double up = MaxDiff(o.sap_up, ref.ReadFloats("sap_upsampled/" + split), fx.dim);
  EXPECT_LT(up, 1e-5) << "sap_upsampled";
  // sap_grid: the reference's NaN rows must be exactly our empty rows; the others agree.
  const auto grid_ref = ref.ReadFloats("sap_grid/" + split);
  int64_t nan_rows = 0;
  for (size_t s = 0; s < o.grid_empty.size(); ++s) {
    const bool nan = std::isnan(grid_ref[s * fx.dim]);
    nan_rows += nan;
    EXPECT_EQ(nan, o.grid_empty[s] != 0) << "segment " << s;
  }
  EXPECT_EQ(nan_rows, split == "db" ? 29 : 10);
  const double grid = MaxDiff(o.sap_grid, grid_ref, fx.dim, &o.grid_empty);
  EXPECT_LT(grid, 1e-5) << "sap_grid (non-NaN rows)";
  const double gap = MaxDiff(o.gap, ref.ReadFloats("gap/" + split), fx.dim);
  EXPECT_LT(gap, 1e-5) << "gap";
  const double s1 = MaxDiff(o.soft1, ref.ReadFloats("soft_vlad_global_t1/" + split), 32 * fx.dim);
  const double s10 = MaxDiff(o.soft10, ref.ReadFloats("soft_vlad_global_t10/" + split), 32 * fx.dim);
  EXPECT_LT(s1, 1e-5) << "soft VLAD T=1";
  EXPECT_LT(s10, 1e-5) << "soft VLAD T=10";
  RecordProperty("max_abs_diffs", fmt::format("sap_upsampled {:.3g} sap_grid {:.3g} gap {:.3g} soft_t1 {:.3g} "
                                              "soft_t10 {:.3g}", up, grid, gap, s1, s10));
  std::printf("[%s] max |ours - reference|: sap_upsampled %.3g, sap_grid %.3g, gap %.3g, soft T=1 %.3g, T=10 %.3g\n",
              split.c_str(), up, grid, gap, s1, s10);
}

INSTANTIATE_TEST_SUITE_P(Fixture, PoolingParity, ::testing::Values("db", "q"));

std::vector<std::vector<int64_t>> Rows(const std::vector<int64_t>& flat, size_t cols) {
  std::vector<std::vector<int64_t>> r;
  for (size_t i = 0; i + cols <= flat.size(); i += cols) r.emplace_back(flat.begin() + i, flat.begin() + i + cols);
  return r;
}

TEST(PoolingParity, SapUpsampledRetrievalRankingAndRecall) {
  const auto& ref = SapFixture();
  const auto& fx = test::ReferenceFixture::Get();
  const int D = fx.dim;
  const std::vector<float> db = L2Rows(Ours("db").sap_up, D), q = L2Rows(Ours("q").sap_up, D);
  FlatL2Index index(D);
  index.Add(db.data(), static_cast<int64_t>(db.size() / D));
  const int64_t nq = static_cast<int64_t>(q.size() / D);
  const SearchResult r = index.Search(q.data(), nq, 200);
  const auto ref_i = ref.ReadInt64s("sap_upsampled/faiss_I");
  SegmentMatches m{nq, 50, {}, {}};
  int64_t differing = 0;
  for (int64_t i = 0; i < nq; ++i)
    for (int j = 0; j < 50; ++j) {
      m.labels.push_back(r.label(i, j));
      m.distances.push_back(r.distance(i, j));
      differing += r.label(i, j) != ref_i[i * 50 + j];
    }
  EXPECT_EQ(differing, 0) << "faiss_I entries differing";
  const std::vector<int64_t> q_off = Offsets(ref.ReadInt64s("segments/q_image"), fx.q_names.size());
  RankingOptions ro;
  ro.top_k = 5;
  const Ranking ranking = RankImages(m, q_off, ref.ReadInt64s("segments/db_image"), ro);
  EXPECT_EQ(ranking.images, Rows(ref.ReadInt64s("sap_upsampled/top5"), 5));
  RecallOptions rec;
  rec.ks = {1, 2, 3, 4, 5};
  const RecallResult recall = ComputeRecall(ranking.images, fx.positives, rec);
  const auto ref_recall = ref.ReadDoubles("sap_upsampled/recall");
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(recall.recall[k], ref_recall[k], 1e-12) << "R@" << k + 1;
}

class GlobalRetrievalParity : public ::testing::TestWithParam<std::string> {};

// get_recall: sklearn KDTree (exact L2) top-5 of the normalised query descriptors, recall in percent.
TEST_P(GlobalRetrievalParity, KdTreeTop5AndRecall) {
  const std::string which = GetParam();
  const auto& ref = SapFixture();
  const auto& fx = test::ReferenceFixture::Get();
  auto pick = [&](const Split& s) { return which == "gap" ? s.gap : which == "soft_vlad_global_t1" ? s.soft1 : s.soft10; };
  const int D = which == "gap" ? fx.dim : 32 * fx.dim;
  const std::vector<float> db = L2Rows(pick(Ours("db")), D), q = L2Rows(pick(Ours("q")), D);
  FlatL2Index index(D);
  index.Add(db.data(), static_cast<int64_t>(db.size() / D));
  const SearchResult r = index.Search(q.data(), static_cast<int64_t>(q.size() / D), 5);
  EXPECT_EQ(Rows(r.labels, 5), Rows(ref.ReadInt64s(which + "/top5"), 5));
  RecallOptions rec;
  rec.ks = {1, 2, 3, 4, 5};
  const RecallResult recall = ComputeRecall(Rows(r.labels, 5), fx.positives, rec);
  const auto ref_recall = ref.ReadDoubles(which + "/recall_percent");
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(100.0 * recall.recall[k], ref_recall[k], 1e-9) << which << " R@" << k + 1;
}

INSTANTIATE_TEST_SUITE_P(Fixture, GlobalRetrievalParity,
                         ::testing::Values("gap", "soft_vlad_global_t1", "soft_vlad_global_t10"));

}  // namespace
}  // namespace vpr
