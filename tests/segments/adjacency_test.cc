#include "segments/adjacency.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "random_masks.h"
#include "test_support.h"

namespace vpr {
namespace {

std::vector<int> Row(const BoolMatrix& A, int r) {
  std::vector<int> out;
  for (int c = 0; c < A.n; ++c)
    if (A.at(r, c)) out.push_back(c);
  return out;
}

ImageMasks MasksFromPixels(int h, int w, const std::vector<std::vector<std::pair<int, int>>>& on) {
  ImageMasks m;
  m.image = "hand.jpg";
  m.height = h;
  m.width = w;
  m.bits.assign(on.size() * h * w, 0);
  for (size_t s = 0; s < on.size(); ++s) {
    m.keys.push_back(std::to_string(s));
    for (auto [r, c] : on[s]) m.bits[s * h * w + r * w + c] = 1;
  }
  return m;
}

TEST(Centroids, MeanColumnAndRow) {
  // Mask 0: pixels (row 1, col 2) and (row 3, col 4): centroid x = 3, y = 2.
  const ImageMasks m = MasksFromPixels(5, 6, {{{1, 2}, {3, 4}}, {{0, 0}}});
  const auto c = MaskCentroids(m);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0].x, 3.0);
  EXPECT_DOUBLE_EQ(c[0].y, 2.0);
  EXPECT_DOUBLE_EQ(c[1].x, 0.0);
}

// np.nonzero(m).mean(1)[::-1] pixel by pixel.
Point2 NaiveCentroid(const uint8_t* m, int h, int w) {
  int64_t n = 0, sr = 0, sc = 0;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      if (m[r * w + c]) ++n, sr += r, sc += c;
  if (n == 0) return {NAN, NAN};
  return {static_cast<double>(sc) / static_cast<double>(n), static_cast<double>(sr) / static_cast<double>(n)};
}

TEST(Centroids, EqualPerPixelSumsOnRandomMasks) {
  // SAM sizes; heights around the 255-row blocks of the column counters; widths not multiples of 16; a pixel.
  const std::pair<int, int> shapes[] = {{240, 320}, {255, 17}, {256, 33}, {511, 5}, {600, 37}, {3, 1000}, {1, 1}};
  uint32_t seed = 100;
  for (auto [h, w] : shapes) {
    const ImageMasks m = RandomMasks(h, w, 12, seed++);
    const std::vector<Point2> c = MaskCentroids(m);
    for (size_t s = 0; s < m.count(); ++s) {
      const Point2 want = NaiveCentroid(m.mask(s), h, w);
      if (std::isnan(want.x)) {
        EXPECT_TRUE(std::isnan(c[s].x) && std::isnan(c[s].y)) << h << "x" << w << " mask " << s;
        continue;
      }
      // Exactly: both divide the same integer sums.
      EXPECT_EQ(c[s].x, want.x) << h << "x" << w << " mask " << s;
      EXPECT_EQ(c[s].y, want.y) << h << "x" << w << " mask " << s;
    }
  }
}

TEST(Delaunay, SquareWithCentre) {
  // Four corners and the centre: the centre touches every corner, each corner its two sides, no diagonals.
  const std::vector<Point2> p = {{0, 0}, {10, 0}, {0, 10}, {10, 10}, {5, 5}};
  const Adjacency a = DelaunayAdjacency(p, {}, "test");
  EXPECT_TRUE(a.delaunay_used);
  EXPECT_EQ(Row(a.A, 4), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(Row(a.A, 0), (std::vector<int>{0, 1, 2, 4}));
  EXPECT_EQ(Row(a.A, 3), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_TRUE(a.coplanar.empty());
}

TEST(Delaunay, CodeRuleForFewerThanFourMasks) {
  AdjacencyOptions code;
  const Adjacency a3 = DelaunayAdjacency({{0, 0}, {5, 0}, {0, 5}}, code, "t");
  EXPECT_FALSE(a3.delaunay_used);
  EXPECT_FALSE(a3.expand);
  // The released code's quirk: row 2 is [1, 1, 0] - it does not contain mask 2 itself.
  EXPECT_EQ(Row(a3.A, 2), (std::vector<int>{0, 1}));
  EXPECT_EQ(Row(a3.A, 0), (std::vector<int>{0, 1}));
  EXPECT_EQ(Row(DelaunayAdjacency({{1, 1}}, code, "t").A, 0), (std::vector<int>{0}));
  EXPECT_EQ(Row(DelaunayAdjacency({{1, 1}, {2, 2}}, code, "t").A, 1), (std::vector<int>{0, 1}));
  // Order is ignored for these images.
  EXPECT_EQ(OrderAdjacency(a3, 3), a3.A);
  EXPECT_EQ(OrderAdjacency(a3, 0), BoolMatrix::Identity(3));
}

TEST(Delaunay, CorrectedRuleConnectsSmallImagesFully) {
  AdjacencyOptions corrected;
  corrected.small_rule = SmallImageRule::kCorrected;
  const Adjacency a = DelaunayAdjacency({{0, 0}, {5, 0}, {0, 5}}, corrected, "t");
  for (int r = 0; r < 3; ++r) EXPECT_EQ(Row(a.A, r), (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(a.expand);
  EXPECT_THROW_WITH(ParseEnum<SmallImageRule>("whatever", "regions.small_image_rule"), "whatever",
                    "code, corrected");
}

TEST(Delaunay, DuplicateCentroidIsIsolated) {
  // Points 1 and 4 coincide: Qhull keeps one as a vertex and reports the other as coplanar; the dropped one
  // ends up with only its self-loop and no other row contains it.
  const std::vector<Point2> p = {{0, 0}, {5, 5}, {10, 0}, {5, 12}, {5, 5}};
  const Adjacency a = DelaunayAdjacency(p, {}, "t");
  ASSERT_EQ(a.coplanar.size(), 1u);
  const int dropped = a.coplanar[0];
  EXPECT_TRUE(dropped == 1 || dropped == 4);
  EXPECT_EQ(Row(a.A, dropped), (std::vector<int>{dropped}));
  for (int r = 0; r < 5; ++r)
    if (r != dropped) {
      EXPECT_EQ(a.A.at(r, dropped), 0) << r;
    }
  const int kept = dropped == 1 ? 4 : 1;
  EXPECT_EQ(Row(a.A, kept).size(), 4u);  // itself + the three hull points
}

TEST(Delaunay, CollinearCentroidsGiveAPathGraph) {
  // Four masks on a diagonal line, listed out of order: the reference crashes (QH6154); we connect
  // consecutive masks along the line.
  const std::vector<Point2> p = {{3, 3}, {0, 0}, {2, 2}, {1, 1}};
  const Adjacency a = DelaunayAdjacency(p, {}, "t");
  EXPECT_TRUE(a.collinear_fallback);
  EXPECT_EQ(Row(a.A, 1), (std::vector<int>{1, 3}));     // (0,0) - (1,1)
  EXPECT_EQ(Row(a.A, 3), (std::vector<int>{1, 2, 3}));  // (1,1) between (0,0) and (2,2)
  EXPECT_EQ(Row(a.A, 0), (std::vector<int>{0, 2}));     // (3,3) end
  // Order 2 reaches two hops along the line.
  const BoolMatrix B = OrderAdjacency(a, 2);
  EXPECT_EQ(Row(B, 1), (std::vector<int>{1, 2, 3}));
  // Vertical line with a duplicate: ordered by (x, y, index), duplicates adjacent.
  const Adjacency v = DelaunayAdjacency({{4, 0}, {4, 7}, {4, 3}, {4, 3}, {4, 9}}, {}, "t");
  EXPECT_TRUE(v.collinear_fallback);
  EXPECT_EQ(Row(v.A, 2), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(Row(v.A, 3), (std::vector<int>{1, 2, 3}));
  // All centroids identical: still no crash.
  EXPECT_NO_THROW(DelaunayAdjacency({{1, 1}, {1, 1}, {1, 1}, {1, 1}}, {}, "t"));
}

TEST(Delaunay, EmptyMaskIsAnError) {
  const ImageMasks m = MasksFromPixels(4, 4, {{{0, 0}}, {}, {{1, 1}}, {{2, 3}}, {{3, 0}}});
  EXPECT_THROW_WITH(DelaunayAdjacency(MaskCentroids(m), {}, "masks of image 'x.jpg'"), "x.jpg", "mask 1");
}

TEST(OrderExpansion, ReachabilityWithinOHops) {
  BoolMatrix A = BoolMatrix::Identity(5);
  for (int i = 0; i + 1 < 5; ++i) A.at(i, i + 1) = A.at(i + 1, i) = 1;  // path 0-1-2-3-4
  EXPECT_EQ(MatrixPowerBool(A, 0), BoolMatrix::Identity(5));
  EXPECT_EQ(MatrixPowerBool(A, 1), A);
  const BoolMatrix B3 = MatrixPowerBool(A, 3);
  EXPECT_EQ(Row(B3, 0), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(Row(B3, 2), (std::vector<int>{0, 1, 2, 3, 4}));
}

// binarise(A^o) by o - 1 boolean products, entry by entry.
BoolMatrix NaivePower(const BoolMatrix& A, int order) {
  if (order == 0) return BoolMatrix::Identity(A.n);
  BoolMatrix P = A;
  for (int step = 1; step < order; ++step) {
    BoolMatrix Q(A.n);
    for (int i = 0; i < A.n; ++i)
      for (int j = 0; j < A.n; ++j)
        for (int k = 0; k < A.n && !Q.at(i, j); ++k) Q.at(i, j) = P.at(i, k) && A.at(k, j);
    P = std::move(Q);
  }
  return P;
}

TEST(OrderExpansion, EqualsNaiveProductsOnRandomMatrices) {
  // Sizes around the 64-bit words of the bit rows, densities from a sparse adjacency to a full one.
  std::mt19937 rng(5);
  for (int n : {0, 1, 2, 63, 64, 65, 130})
    for (double density : {0.0, 0.03, 0.2, 1.0}) {
      BoolMatrix A = BoolMatrix::Identity(n);
      std::bernoulli_distribution on(density);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          if (on(rng)) A.at(i, j) = A.at(j, i) = 1;
      for (int order = 0; order <= 4; ++order)
        EXPECT_EQ(MatrixPowerBool(A, order), NaivePower(A, order)) << "n " << n << " density " << density
                                                                   << " order " << order;
    }
}

TEST(ExpandRegions, OrOfNeighbourRows) {
  RegionSet M(3, 70);
  M.Set(0, 1);
  M.Set(1, 65);
  M.Set(2, 3);
  BoolMatrix B = BoolMatrix::Identity(3);
  B.at(0, 1) = 1;
  const RegionSet S = ExpandRegions(B, M);
  EXPECT_TRUE(S.Get(0, 1));
  EXPECT_TRUE(S.Get(0, 65));
  EXPECT_FALSE(S.Get(0, 3));
  EXPECT_EQ(S.RowCount(0), 2);
  EXPECT_EQ(S.RowCount(2), 1);
}

}  // namespace
}  // namespace vpr
