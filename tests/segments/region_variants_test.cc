// Region sources of issue 6: square patches (table 7), local grid cells (supp. table 9), the OOI virtual segment
// (table 4) and the IoU filter of database SuperSegments (section 5.5).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "segments/grid.h"
#include "segments/iou_filter.h"
#include "segments/local.h"
#include "segments/object.h"
#include "segments/patches.h"
#include "segments/query_crop.h"
#include "segments/region_source.h"
#include "random_masks.h"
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

TEST(IouFilter, TableHoldsAreasAndNonEmptyIntersections) {
  const RegionSet M = Rows(9, {{0, 1, 2, 3}, {0, 1, 2}, {6, 7}, {2, 3, 4, 5}, {0, 1, 2}});
  const IouTable t = MakeIouTable(M);
  EXPECT_EQ(t.area, (std::vector<int64_t>{4, 3, 2, 4, 3}));
  // 2 = {6, 7} meets nothing; 1 and 3 share pixel 2, and so do 3 and 4.
  EXPECT_EQ(t.pairs, (std::vector<IouPair>{{0, 1, 3}, {0, 3, 2}, {0, 4, 3}, {1, 3, 1}, {1, 4, 3}, {3, 4, 1}}));
  for (double psi : {0.0, 0.3, 0.5, 0.8, 1.0}) EXPECT_EQ(IouFilterKept(t, psi), IouFilterKept(M, psi)) << psi;
  EXPECT_THROW_WITH(IouFilterKept(t, -0.1), "iou_filter.psi = -0.1");
}

// The table (word-range pruning, sparse pairs) against plain per-pixel counting and a naive filter, on random
// rectangles of a 24x20 picture (480 pixels = 8 words a row, so most pairs are pruned).
TEST(IouFilter, TableAndFilterAgreeWithNaiveOnRandomRectangles) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int W = 24, H = 20, S = 2 + static_cast<int>(rng() % 40);
    RegionSet M(S, W * H);
    for (int s = 0; s < S; ++s) {
      const int x0 = static_cast<int>(rng() % W), y0 = static_cast<int>(rng() % H);
      const int x1 = x0 + static_cast<int>(rng() % (W - x0)), y1 = y0 + static_cast<int>(rng() % (H - y0));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) M.Set(s, y * W + x);
    }
    std::vector<std::vector<int64_t>> inter(S, std::vector<int64_t>(S, 0));
    for (int a = 0; a < S; ++a)
      for (int b = 0; b < S; ++b)
        for (int p = 0; p < W * H; ++p) inter[a][b] += M.Get(a, p) && M.Get(b, p);
    const IouTable t = MakeIouTable(M);
    std::vector<IouPair> expected;
    for (int a = 0; a < S; ++a)
      for (int b = a + 1; b < S; ++b)
        if (inter[a][b] > 0) expected.push_back({a, b, inter[a][b]});
    ASSERT_EQ(t.pairs, expected) << trial;
    for (double psi : {0.0, 0.1, 0.5, 0.9, 1.0}) {
      // Naive: by area descending, index order on ties; IoU as a division.
      std::vector<int> order(S);
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return inter[a][a] > inter[b][b]; });
      std::vector<int> kept;
      for (int s : order) {
        bool drop = false;
        for (int k : kept) drop = drop || double(inter[s][k]) / double(inter[s][s] + inter[k][k] - inter[s][k]) > psi;
        if (!drop) kept.push_back(s);
      }
      std::sort(kept.begin(), kept.end());
      EXPECT_EQ(IouFilterKept(t, psi), kept) << "trial " << trial << " psi " << psi;
    }
  }
}

// regions.query_crop by hand: 4x4 masks of an 8x8 original image; box x, y in [2, 5]. Mask pixel c covers
// original [2c, 2c + 2) with centre 2c + 1 = 1, 3, 5, 7: columns and rows 1 and 2 are inside.
TEST(QueryCrop, ClipsEachMaskToTheScaledBoxAndDropsEmptyOnes) {
  ImageMasks m;
  m.image = "q.jpg";
  m.height = m.width = 4;
  m.keys = {"full", "corner", "far", "inside"};
  m.bits.assign(4 * 16, 0);
  for (int p = 0; p < 16; ++p) m.bits[p] = 1;  // "full"
  m.bits[16 + 0] = 1;                          // "corner": pixel (0, 0), outside
  m.bits[32 + 15] = 1;                         // "far": pixel (3, 3), outside
  m.bits[48 + 2 * 4 + 1] = 1;                  // "inside": pixel (2, 1)
  const ImageMasks c = CropMasksToBox(m, {2, 2, 5, 5}, ImageSize{8, 8});
  EXPECT_EQ(c.keys, (std::vector<std::string>{"full", "inside"}));
  ASSERT_EQ(c.bits.size(), 32u);
  std::vector<uint8_t> full(16, 0);
  for (int p : {5, 6, 9, 10}) full[p] = 1;  // rows 1-2, columns 1-2
  EXPECT_EQ(std::vector<uint8_t>(c.bits.begin(), c.bits.begin() + 16), full);
  std::vector<uint8_t> inside(16, 0);
  inside[9] = 1;
  EXPECT_EQ(std::vector<uint8_t>(c.bits.begin() + 16, c.bits.end()), inside);
  // The scale is per axis: a 16x8 original halves the box's columns (centres 2, 6, 10, 14 in x).
  const ImageMasks wide = CropMasksToBox(m, {0, 0, 3, 7}, ImageSize{16, 8});
  EXPECT_EQ(wide.keys, (std::vector<std::string>{"full", "corner"}));
  EXPECT_EQ(std::count(wide.bits.begin(), wide.bits.begin() + 16, 1), 4);  // column 0, every row
  // The whole image as the box changes nothing.
  EXPECT_EQ(CropMasksToBox(m, {0, 0, 8, 8}, ImageSize{8, 8}).bits, m.bits);
  EXPECT_THROW_WITH(CropMasksToBox(m, {5, 2, 2, 5}, ImageSize{8, 8}), "q.jpg", "is not a box");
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

TEST(SamSource, OnePassEqualsGridMappingAndCentroidAdjacency) {
  // The source pools each mask and takes its centroid in one pass; the result is the two passes' result.
  const GridMapping g(640, 480, 320, 240);
  ImageMasks m = RandomMasks(240, 320, 40, 7);
  const size_t plane = size_t{240} * 320;
  m.bits.erase(m.bits.begin(), m.bits.begin() + plane);  // mask 0 of RandomMasks is empty
  m.keys.erase(m.keys.begin());
  RegionOptions o;
  RegionInput in;
  in.image = m.image;
  in.masks = &m;
  const ImageSegments seg = MakeRegionSource(o, g)->Segments(in, /*need_adjacency=*/true, false);
  EXPECT_EQ(seg.base, g.MasksToGrid(m));
  ASSERT_TRUE(seg.adjacency);
  EXPECT_EQ(seg.adjacency->A, DelaunayAdjacency(MaskCentroids(m), {}, "two passes").A);
  // An empty mask is still refused, by its index and key.
  std::fill(m.bits.begin() + 5 * plane, m.bits.begin() + 6 * plane, 0);
  EXPECT_THROW_WITH(MakeRegionSource(o, g)->Segments(in, true, false), "mask 5", "random_7.jpg");
}

}  // namespace
}  // namespace vpr
