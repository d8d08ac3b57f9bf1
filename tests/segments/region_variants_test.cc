// Region sources of issue 6: square patches (table 7), local grid cells (supp. table 9), the OOI virtual segment
// (table 4) and the IoU filter of database SuperSegments (section 5.5).
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "segments/grid.h"
#include "segments/iou_filter.h"
#include "segments/local.h"
#include "segments/object.h"
#include "segments/patches.h"
#include "test_support.h"

namespace vpr {
namespace {

TEST(Patches, HandWorkedLayoutOn3x3Grid) {
  // 42x42 image = 3x3 grid of 14-pixel cells; P = 16 gives 3x3 patches, the last row/column 10 pixels wide.
  const PatchLayout l = MakePatchLayout(42, 42, 16);
  EXPECT_EQ(l.rows, 3);
  EXPECT_EQ(l.cols, 3);
  const RegionSet R = PatchRegions(l, 3, 3);
  // Patch (0,0) = pixels 0..15: cells 0..1 in each direction (pixel 14, 15 fall in cell 1).
  EXPECT_EQ(R.RowCount(0), 4);
  EXPECT_TRUE(R.Get(0, 0) && R.Get(0, 1) && R.Get(0, 3) && R.Get(0, 4));
  // Patch (1,1) = pixels 16..31: cells 1..2; patch (2,2) = pixels 32..41: cell 2 only.
  EXPECT_EQ(R.RowCount(4), 4);
  EXPECT_TRUE(R.Get(4, 4) && R.Get(4, 5) && R.Get(4, 7) && R.Get(4, 8));
  EXPECT_EQ(R.RowCount(8), 1);
  EXPECT_TRUE(R.Get(8, 8));
  // 8-neighbourhood: the centre touches all 9, a corner 4, an edge patch 6.
  const BoolMatrix A = PatchAdjacency(l);
  int centre = 0, corner = 0, edge = 0;
  for (int u = 0; u < 9; ++u) {
    centre += A.at(4, u);
    corner += A.at(0, u);
    edge += A.at(1, u);
  }
  EXPECT_EQ(centre, 9);
  EXPECT_EQ(corner, 4);
  EXPECT_EQ(edge, 6);
  EXPECT_THROW_WITH(MakePatchLayout(42, 42, 0), "regions.patch_size = 0");
}

TEST(Patches, GridRegionsEqualGridMappingOfThePixelMasks) {
  for (int P : {16, 32, 50}) {
    const int W = 14 * 7 + 3, H = 14 * 5;  // a width that is not a multiple of 14: last cell absorbs the rest
    const PatchLayout l = MakePatchLayout(W, H, P);
    const ImageMasks m = PatchPixelMasks(l, W, H);
    ASSERT_EQ(static_cast<int>(m.count()), l.count());
    // Every pixel lies in exactly one patch.
    for (int p = 0; p < W * H; ++p) {
      int n = 0;
      for (size_t s = 0; s < m.count(); ++s) n += m.mask(s)[p];
      ASSERT_EQ(n, 1) << "pixel " << p;
    }
    const GridMapping g(W, H, W, H);
    EXPECT_EQ(PatchRegions(l, g.grid_h(), g.grid_w()), g.MasksToGrid(m)) << "P = " << P;
  }
}

TEST(LocalRegions, SeededUniformWithoutReplacement) {
  const auto a = SampleLocalCells(100, 10, 42, "db", 3);
  EXPECT_EQ(a.size(), 10u);
  EXPECT_EQ(std::set<int>(a.begin(), a.end()).size(), 10u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(a, SampleLocalCells(100, 10, 42, "db", 3));
  EXPECT_NE(a, SampleLocalCells(100, 10, 42, "q", 3));
  EXPECT_NE(a, SampleLocalCells(100, 10, 42, "db", 4));
  EXPECT_NE(a, SampleLocalCells(100, 10, 43, "db", 3));
  EXPECT_EQ(SampleLocalCells(9, 20, 1, "db", 0).size(), 9u);  // S >= N: every cell
  // Uniformity: over 3000 draws of 3 of 9 cells every cell is picked about 1000 times.
  std::vector<int> hits(9, 0);
  for (int i = 0; i < 3000; ++i)
    for (int c : SampleLocalCells(9, 3, 7, "db", i)) ++hits[c];
  for (int c = 0; c < 9; ++c) EXPECT_NEAR(hits[c], 1000, 120) << "cell " << c;
  const RegionSet R = LocalRegions(9, 3, 7, "db", 0);
  EXPECT_EQ(R.rows(), 3);
  for (int s = 0; s < 3; ++s) EXPECT_EQ(R.RowCount(s), 1);
  EXPECT_EQ(AverageSegmentsPerImage({10, 11, 12, 12}), 11);  // 11.25
  EXPECT_EQ(AverageSegmentsPerImage({1, 2}), 2);             // 1.5 rounds up
  EXPECT_THROW_WITH(SampleLocalCells(9, 0, 1, "db", 0), "regions.count = 0");
}

RegionSet Rows(int cols, std::initializer_list<std::initializer_list<int>> rows) {
  RegionSet R(static_cast<int>(rows.size()), cols);
  int r = 0;
  for (const auto& row : rows) {
    for (int p : row) R.Set(r, p);
    ++r;
  }
  return R;
}

TEST(IouFilter, HandChecked) {
  // 3x3 masks: 0 = {0,1,2,3} (area 4), 1 = {0,1,2} (3; IoU with 0 = 3/4), 2 = {6,7} (2; disjoint),
  // 3 = {2,3,4,5} (4; IoU with 0 = 2/6), 4 = {0,1,2} (a copy of 1).
  const RegionSet M = Rows(9, {{0, 1, 2, 3}, {0, 1, 2}, {6, 7}, {2, 3, 4, 5}, {0, 1, 2}});
  // Order by area: 0, 3 (area 4, index order), 1, 4, 2.
  EXPECT_EQ(IouFilterKept(M, 1.0), (std::vector<int>{0, 1, 2, 3, 4}));
  // psi 0.8: 3 (IoU 1/3 with 0) and 1 (3/4 with 0, 1/6 with 3) stay; 4 is a copy of 1 (IoU 1): dropped.
  EXPECT_EQ(IouFilterKept(M, 0.8), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(IouFilterKept(M, 0.5), (std::vector<int>{0, 2, 3}));  // 1 and 4: 3/4 with 0
  // psi 0.3: 3 ties with 0 in area and comes later, so 0 is kept and 3 (IoU 1/3) dropped.
  EXPECT_EQ(IouFilterKept(M, 0.3), (std::vector<int>{0, 2}));
  EXPECT_EQ(IouFilterKept(M, 0.0), (std::vector<int>{0, 2}));  // disjoint (IoU 0) is never "> 0"
  EXPECT_THROW_WITH(IouFilterKept(M, 1.5), "iou_filter.psi = 1.5");
}

ImageMasks TwoMasks() {
  ImageMasks m;
  m.image = "img.jpg";
  m.height = 2;
  m.width = 3;
  m.keys = {"0", "1"};
  m.bits = {1, 1, 0, 0, 0, 0,   // mask 0: top-left two pixels
            0, 0, 0, 0, 1, 1};  // mask 1: bottom-right two
  return m;
}

TEST(IouFilter, SuperSegmentPixelMasksAreTheOrOfTheirBaseMasks) {
  BoolMatrix B = BoolMatrix::Identity(2);
  B.at(0, 1) = 1;
  const RegionSet P = SuperSegmentPixelMasks(TwoMasks(), B);
  EXPECT_EQ(P.cols(), 6);
  EXPECT_EQ(P.RowCount(0), 4);
  EXPECT_EQ(P.RowCount(1), 2);
  EXPECT_EQ(IntersectionCount(P, 0, P, 1), 2);
  EXPECT_EQ(IouFilterKept(P, 0.4), (std::vector<int>{0}));  // IoU 2/4 = 0.5 > 0.4: row 1 dropped
  EXPECT_EQ(IouFilterKept(P, 0.5), (std::vector<int>{0, 1}));  // 0.5 is not > 0.5
}

TEST(ObjectSegment, AppendedAsTheLastMask) {
  int v = -1;
  const ImageMasks out = AppendObjectSegment(TwoMasks(), {0, 1, 1, 0, 1, 0}, 3, 2, "sign", &v);
  EXPECT_EQ(v, 2);
  EXPECT_EQ(out.count(), 3u);
  EXPECT_EQ(out.keys.back(), "ooi:sign");
  EXPECT_EQ(std::vector<uint8_t>(out.mask(2), out.mask(2) + 6), (std::vector<uint8_t>{0, 1, 1, 0, 1, 0}));
  EXPECT_THROW_WITH(AppendObjectSegment(TwoMasks(), std::vector<uint8_t>(4, 1), 2, 2, "sign", &v), "object 'sign'",
                    "img.jpg", "2x2", "3x2");
  EXPECT_THROW_WITH(AppendObjectSegment(TwoMasks(), std::vector<uint8_t>(6, 0), 3, 2, "sign", &v), "covers no pixel");
}

}  // namespace
}  // namespace vpr
