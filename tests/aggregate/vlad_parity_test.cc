// VLAD parity with the original code on the reference fixture: hard assignment labels, SuperSegment VLAD for
// orders 0-3 (within 1e-5) and the AnyLoc global VLAD.
#include <gtest/gtest.h>

#include "aggregate/vlad.h"
#include "reference_fixture.h"
#include "segments/adjacency.h"
#include "segments/grid.h"
#include "test_support.h"

namespace vpr {
namespace {

class VladParity : public ::testing::TestWithParam<std::string> {};

TEST_P(VladParity, LabelsAndDescriptorsMatchTheReference) {
  const std::string split = GetParam();
  const auto& fx = test::ReferenceFixture::Get();
  const auto centres = fx.out.ReadFloats("inputs/c_centers");
  const Vocabulary vocab = Vocabulary::FromCenters(centres, 32, fx.dim, "inputs/c_centers");
  const MaskCache masks(fx.masks(split));
  const FeatureCache feats(fx.features(split));
  const GridMapping grid(fx.image_w, fx.image_h, fx.sam_w, fx.sam_h);
  const int N = grid.num_patches(), V = 32 * fx.dim;
  const auto ref_labels = fx.out.ReadInt64s("per_image/" + split + "/labels");
  std::vector<std::vector<float>> ref_vlad;
  for (int o = 0; o <= 3; ++o) ref_vlad.push_back(fx.out.ReadFloats(fmt::format("vlad/o{}/{}", o, split)));
  const auto ref_global = fx.out.ReadFloats(fmt::format("retrieval/global_anyloc/{}_vlad", split));
  const auto& offsets = fx.offsets(split);
  double worst = 0, worst_global = 0;
  for (size_t i = 0; i < fx.names(split).size(); ++i) {
    const std::string& name = fx.names(split)[i];
    const ImageMasks m = masks.Read(name, false, fx.sam_h, fx.sam_w);
    const FeatureGrid f = feats.Read(name, fx.grid_h, fx.grid_w, fx.dim);
    const AssignedFeatures a = AssignFeatures(f, vocab);
    for (int p = 0; p < N; ++p) ASSERT_EQ(a.labels[p], ref_labels[i * N + p]) << split << " image " << i << " patch " << p;
    const RegionSet M = grid.MasksToGrid(m);
    const Adjacency adj = DelaunayAdjacency(MaskCentroids(m), {}, name);
    for (int o = 0; o <= 3; ++o) {
      const std::vector<double> v = HardVlad(a, ExpandRegions(OrderAdjacency(adj, o), M));
      for (int s = 0; s < static_cast<int>(m.count()); ++s)
        for (int d = 0; d < V; ++d)
          worst = std::max(worst, std::abs(v[s * V + d] - ref_vlad[o][(offsets[i] + s) * V + d]));
    }
    const std::vector<double> gv = GlobalVlad(a);
    for (int d = 0; d < V; ++d) worst_global = std::max(worst_global, std::abs(gv[d] - ref_global[i * V + d]));
  }
  EXPECT_LT(worst, 1e-5) << "max |VLAD - reference| over orders 0-3";
  EXPECT_LT(worst_global, 1e-5) << "max |global VLAD - reference|";
  RecordProperty("max_abs_vlad_diff", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(Fixture, VladParity, ::testing::Values("db", "q"));

}  // namespace
}  // namespace vpr
