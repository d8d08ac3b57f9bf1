// Parity with the original SegVLAD code on the reference fixture: centroids, Delaunay adjacency (incl. the
// <4-mask quirk and Qhull's choice on duplicate centroids), order expansion and SuperSegment grid masks.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "reference_fixture.h"
#include "segments/adjacency.h"
#include "segments/grid.h"
#include "test_support.h"

namespace vpr {
namespace {

class SegmentsParity : public ::testing::TestWithParam<std::string> {};

TEST_P(SegmentsParity, CentroidsAdjacencyAndSuperSegmentsMatchTheReference) {
  const std::string split = GetParam();
  const auto& fx = test::ReferenceFixture::Get();
  const MaskCache masks(fx.masks(split));
  const GridMapping grid(fx.image_w, fx.image_h, fx.sam_w, fx.sam_h);
  const std::string base = "per_image/" + split;
  const auto ref_centroids = fx.out.ReadDoubles(base + "/centroids_xy");
  std::vector<std::vector<uint8_t>> ref_masks;
  for (int o = 0; o <= 3; ++o) ref_masks.push_back(fx.out.ReadBools(base + "/patch_masks/o" + std::to_string(o)));
  const auto& offsets = fx.offsets(split);
  const int N = grid.num_patches();
  ASSERT_EQ(N, fx.grid_h * fx.grid_w);
  int coplanar_images = 0, small_images = 0;
  for (size_t i = 0; i < fx.names(split).size(); ++i) {
    const ImageMasks m = masks.Read(fx.names(split)[i], false, fx.sam_h, fx.sam_w);
    const int S = static_cast<int>(m.count());
    ASSERT_EQ(S, offsets[i + 1] - offsets[i]) << split << " image " << i;
    const auto c = MaskCentroids(m);
    for (int s = 0; s < S; ++s) {
      EXPECT_DOUBLE_EQ(c[s].x, ref_centroids[2 * (offsets[i] + s)]) << i << " " << s;
      EXPECT_DOUBLE_EQ(c[s].y, ref_centroids[2 * (offsets[i] + s) + 1]) << i << " " << s;
    }
    const Adjacency adj = DelaunayAdjacency(c, {}, m.image);
    const std::string g = fmt::format("{}/adjacency/{:05d}", base, i);
    EXPECT_EQ(adj.delaunay_used, S > 3);
    small_images += S <= 3;
    const auto ref_base = fx.out.ReadBools(g + "/base");
    ASSERT_EQ(ref_base.size(), static_cast<size_t>(S) * S);
    EXPECT_EQ(adj.A.v, ref_base) << split << " image " << i << " base adjacency";
    const std::string coplanar = fx.out.ReadStringAttribute(g, "qhull_coplanar");
    std::string ours = "[";
    for (size_t k = 0; k < adj.coplanar.size(); ++k) ours += (k ? ", " : "") + std::to_string(adj.coplanar[k]);
    ours += "]";
    EXPECT_EQ(ours, coplanar) << split << " image " << i;
    coplanar_images += !adj.coplanar.empty();
    const RegionSet M = grid.MasksToGrid(m);
    for (int o = 0; o <= 3; ++o) {
      const BoolMatrix B = OrderAdjacency(adj, o);
      if (o >= 1) {
        EXPECT_EQ(B.v, fx.out.ReadBools(g + "/o" + std::to_string(o))) << split << " " << i << " o" << o;
      }
      const RegionSet R = ExpandRegions(B, M);
      for (int s = 0; s < S; ++s)
        for (int p = 0; p < N; ++p)
          ASSERT_EQ(R.Get(s, p), ref_masks[o][(offsets[i] + s) * N + p] != 0)
              << split << " image " << i << " segment " << s << " patch " << p << " order " << o;
    }
  }
  // The fixture's edge cases were exercised (README: duplicate centroids in db 2 and q 29; 1-3 mask images).
  EXPECT_EQ(coplanar_images, 1);
  EXPECT_GE(small_images, 2);
}

INSTANTIATE_TEST_SUITE_P(Fixture, SegmentsParity, ::testing::Values("db", "q"));

}  // namespace
}  // namespace vpr
