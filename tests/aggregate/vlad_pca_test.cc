// FactorisedVladProjector against the direct path (HardVlad, then PcaProjector) on small random cases with
// hand-placed corner cases (an empty region, a region of one patch, a cluster no patch has), in groups of
// images, and against the reference fixture's projected descriptors for orders 0-3.
#include "aggregate/vlad_pca.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aggregate/vlad.h"
#include "reference_fixture.h"
#include "segments/adjacency.h"
#include "segments/grid.h"
#include "test_support.h"

namespace vpr {
namespace {

struct Image {
  AssignedFeatures a;
  RegionSet regions;
};

// N patches of dimension D assigned to clusters 0..C-2 (cluster C-1 stays empty), S random regions plus an
// empty one, a one-patch one and the whole grid.
Image RandomImage(int n, int d, int c, int s, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Image im;
  im.a.num_patches = n;
  im.a.dim = d;
  im.a.num_clusters = c;
  im.a.labels.resize(n);
  im.a.residuals.resize(static_cast<size_t>(n) * d);
  for (int p = 0; p < n; ++p) im.a.labels[p] = static_cast<int>(rng() % (c - 1));
  for (auto& x : im.a.residuals) x = g(rng);
  im.regions = RegionSet(s + 3, n);
  for (int r = 0; r < s; ++r)
    for (int p = 0; p < n; ++p)
      if (rng() % 3 == 0) im.regions.Set(r, p);
  im.regions.Set(s + 1, static_cast<int>(rng() % n));
  for (int p = 0; p < n; ++p) im.regions.Set(s + 2, p);
  return im;
}

PcaModel RandomModel(int64_t k, int64_t v, bool whiten, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  PcaModel m;
  m.n_components = k;
  m.dim = v;
  m.whiten = whiten;
  m.mean.resize(v);
  for (auto& x : m.mean) x = 0.05f * g(rng);
  m.components.resize(static_cast<size_t>(k * v));
  for (auto& x : m.components) x = g(rng) / std::sqrt(static_cast<float>(v));
  m.explained_variance.resize(k);
  for (int64_t c = 0; c < k; ++c) m.explained_variance[c] = 1.0f / static_cast<float>(c + 1);
  m.solver = "random";
  return m;
}

std::vector<float> Direct(const Image& im, const PcaModel& m, PcaPrecision p) {
  const std::vector<double> v = HardVlad(im.a, im.regions);
  std::vector<float> out(static_cast<size_t>(im.regions.rows()) * m.n_components);
  PcaProjector(m, p, 1).Apply(v.data(), im.regions.rows(), out.data(), true);
  return out;
}

double MaxDiff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double w = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) w = std::max(w, std::abs(double{a[i]} - double{b[i]}));
  return w;
}

TEST(FactorisedVlad, EqualsTheDirectPathOnRandomImages) {
  const int n = 60, d = 16, c = 5, k = 12;
  for (bool whiten : {true, false}) {
    const PcaModel m = RandomModel(k, c * d, whiten, 3);
    const std::vector<Image> images = {RandomImage(n, d, c, 6, 1), RandomImage(n, d, c, 9, 2),
                                       RandomImage(n, d, c, 1, 4)};
    for (PcaPrecision p : {PcaPrecision::kFloat64, PcaPrecision::kFloat32}) {
      SCOPED_TRACE(std::string(EnumName(p)) + (whiten ? " whiten" : " no whiten"));
      const FactorisedVladProjector fp(m, c, d, p);
      // The three images as one group, and each alone.
      std::vector<std::vector<float>> group(images.size());
      std::vector<FactorisedVladInput> in;
      std::vector<float*> out;
      for (size_t i = 0; i < images.size(); ++i) {
        group[i].resize(static_cast<size_t>(images[i].regions.rows()) * k);
        in.push_back({&images[i].a, &images[i].regions});
        out.push_back(group[i].data());
      }
      fp.Apply(in, out);
      for (size_t i = 0; i < images.size(); ++i) {
        std::vector<float> alone(group[i].size());
        fp.Apply({in[i]}, {alone.data()});
        const std::vector<float> direct = Direct(images[i], m, PcaPrecision::kFloat64);
        const double tol = p == PcaPrecision::kFloat64 ? 1e-6 : 1e-4;
        EXPECT_LT(MaxDiff(group[i], direct), tol) << "image " << i << " in the group vs direct";
        EXPECT_LT(MaxDiff(alone, direct), tol) << "image " << i << " alone vs direct";
        // Unit rows, including the empty region's (its projection is -mean_ W^T, then normalised).
        for (int s = 0; s < images[i].regions.rows(); ++s) {
          double ss = 0;
          for (int j = 0; j < k; ++j) ss += double{group[i][s * k + j]} * group[i][s * k + j];
          EXPECT_NEAR(ss, 1.0, 1e-5) << "image " << i << " region " << s;
        }
      }
    }
  }
}

// Atoms: patches 0-1 are both in region 0 only (cluster 0), 2-3 in regions 0 and 1 (cluster 1), 4-5 in
// region 1 only (cluster 0); 6-7 lie in no region and count for nothing. Then 8 cells of 8 patches, each with
// patches of two clusters and regions that are unions of cells: every (cell, cluster) pair is one atom of up
// to 8 patches, and the factorised projection of the atom sums still equals the direct path.
TEST(FactorisedVlad, SumsPatchesOfTheSameRegionsAndClusterFirst) {
  Image hand;
  hand.a.num_patches = 8;
  hand.a.dim = 2;
  hand.a.num_clusters = 2;
  hand.a.labels = {0, 0, 1, 1, 0, 0, 1, 1};
  hand.a.residuals.assign(16, 1.0f);
  hand.regions = RegionSet(2, 8);
  for (int p : {0, 1, 2, 3}) hand.regions.Set(0, p);
  for (int p : {2, 3, 4, 5}) hand.regions.Set(1, p);
  EXPECT_EQ(FactorisedVladProjector::CountAtoms(hand.a, hand.regions), 3);

  const int cells = 8, per = 8, n = cells * per, d = 16, c = 4, k = 10;
  Image im = RandomImage(n, d, c, 0, 7);
  std::mt19937 rng(11);
  for (int p = 0; p < n; ++p) im.a.labels[p] = (p / per) % 3 + static_cast<int>(rng() % 2);  // two per cell
  im.regions = RegionSet(12, n);
  for (int r = 0; r < 12; ++r)
    for (int cell = 0; cell < cells; ++cell)
      if (rng() % 2 == 0 || cell == r % cells)
        for (int p = cell * per; p < (cell + 1) * per; ++p) im.regions.Set(r, p);
  const int64_t atoms = FactorisedVladProjector::CountAtoms(im.a, im.regions);
  EXPECT_LE(atoms, 2 * cells);
  EXPECT_GE(atoms, cells);
  const PcaModel m = RandomModel(k, c * d, true, 5);
  const std::vector<float> direct = Direct(im, m, PcaPrecision::kFloat64);
  for (PcaPrecision p : {PcaPrecision::kFloat64, PcaPrecision::kFloat32}) {
    std::vector<float> out(direct.size());
    FactorisedVladProjector(m, c, d, p).Apply({{&im.a, &im.regions}}, {out.data()});
    EXPECT_LT(MaxDiff(out, direct), p == PcaPrecision::kFloat64 ? 1e-6 : 1e-4) << EnumName(p);
  }
}

TEST(FactorisedVlad, RejectsAModelOfAnotherShape) {
  const PcaModel m = RandomModel(4, 40, true, 1);
  EXPECT_THROW(FactorisedVladProjector(m, 3, 16, PcaPrecision::kFloat64), Error);
  const FactorisedVladProjector fp(m, 4, 10, PcaPrecision::kFloat64);
  const Image im = RandomImage(20, 16, 3, 2, 5);  // D = 16, the projector expects 10
  std::vector<float> out(static_cast<size_t>(im.regions.rows()) * 4);
  EXPECT_THROW(fp.Apply({{&im.a, &im.regions}}, {out.data()}), Error);
}

// The reference fixture: factorised projection with the reference's PCA equals its db_proj_l2 / q_proj_l2.
class FactorisedVladFixture : public ::testing::TestWithParam<int> {};

TEST_P(FactorisedVladFixture, MatchesTheReferenceProjection) {
  const int order = GetParam();
  const auto& fx = test::ReferenceFixture::Get();
  const std::string g = "pca/o" + std::to_string(order) + "/";
  const PcaModel m = PcaModel::FromSklearn(fx.Pca(order));
  const Vocabulary vocab = Vocabulary::FromCenters(fx.out.ReadFloats("inputs/c_centers"), 32, fx.dim, "c_centers");
  const GridMapping grid(fx.image_w, fx.image_h, fx.sam_w, fx.sam_h);
  for (const std::string split : {"db", "q"}) {
    const auto ref = fx.out.ReadDoubles(g + split + "_proj_l2");
    const MaskCache masks(fx.masks(split));
    const FeatureCache feats(fx.features(split));
    for (PcaPrecision p : {PcaPrecision::kFloat64, PcaPrecision::kFloat32}) {
      const FactorisedVladProjector fp(m, 32, fx.dim, p);
      double worst = 0;
      for (size_t i = 0; i < fx.names(split).size(); ++i) {
        const std::string& name = fx.names(split)[i];
        const ImageMasks mk = masks.Read(name, false, fx.sam_h, fx.sam_w);
        const AssignedFeatures a = AssignFeatures(feats.Read(name, fx.grid_h, fx.grid_w, fx.dim), vocab);
        const RegionSet r =
            ExpandRegions(OrderAdjacency(DelaunayAdjacency(MaskCentroids(mk), {}, name), order), grid.MasksToGrid(mk));
        std::vector<float> out(static_cast<size_t>(r.rows()) * m.n_components);
        fp.Apply({{&a, &r}}, {out.data()});
        const int64_t off = fx.offsets(split)[i];
        for (size_t j = 0; j < out.size(); ++j)
          worst = std::max(worst, std::abs(double{out[j]} - ref[off * m.n_components + j]));
      }
      EXPECT_LT(worst, p == PcaPrecision::kFloat64 ? 1e-5 : 1e-4) << split << " " << EnumName(p);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Orders, FactorisedVladFixture, ::testing::Values(0, 1, 2, 3));

}  // namespace
}  // namespace vpr
