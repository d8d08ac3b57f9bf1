#include "segments/grid.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

ImageMasks OnePixel(int h, int w, int r, int c) {
  ImageMasks m;
  m.image = "p.jpg";
  m.height = h;
  m.width = w;
  m.keys = {"0"};
  m.bits.assign(h * w, 0);
  m.bits[r * w + c] = 1;
  return m;
}

TEST(NearestSourceIndex, MatchesTorchNearest) {
  EXPECT_EQ(NearestSourceIndex(5, 10, 10), 5);   // same size
  EXPECT_EQ(NearestSourceIndex(7, 10, 20), 3);   // exact x2: dst >> 1
  // 20 -> 42: scale = 20/42 (float32); floor(41 * 0.476190...) = 19, floor(21 * 0.47619) = 10.
  EXPECT_EQ(NearestSourceIndex(41, 20, 42), 19);
  EXPECT_EQ(NearestSourceIndex(21, 20, 42), 10);
  EXPECT_EQ(NearestSourceIndex(0, 20, 42), 0);
}

TEST(GridMapping, ExactHalfResolution) {
  // 28x28 image, 14x14 SAM masks, 2x2 grid: SAM pixel (r, c) covers image rows 2r..2r+1.
  const GridMapping g(28, 28, 14, 14);
  EXPECT_EQ(g.grid_h(), 2);
  EXPECT_EQ(g.grid_w(), 2);
  RegionSet M = g.MasksToGrid(OnePixel(14, 14, 6, 7));  // image rows 12-13 (patch row 0), cols 14-15 (patch col 1)
  EXPECT_EQ(M.RowCount(0), 1);
  EXPECT_TRUE(M.Get(0, 1));
  M = g.MasksToGrid(OnePixel(14, 14, 13, 13));
  EXPECT_TRUE(M.Get(0, 3));
}

TEST(GridMapping, LastPatchAbsorbsTheRemainder) {
  // 30 wide -> 2 patch columns; image columns 14..29 all map to patch column 1 (the crop offset is ignored).
  const GridMapping g(30, 14, 15, 7);
  EXPECT_EQ(g.grid_w(), 2);
  const RegionSet M = g.MasksToGrid(OnePixel(7, 15, 3, 14));  // SAM col 14 -> image cols 28, 29
  EXPECT_TRUE(M.Get(0, 1));
  EXPECT_EQ(M.RowCount(0), 1);
}

TEST(GridMapping, AnyPixelMarksThePatch) {
  // Non-integer ratio (SAM 20 -> image 42): SAM column 9 upsamples to image columns 19, 20 (floor(j*20/42) = 9),
  // which straddle patch columns 1 (14..27): one patch. SAM column 6 -> image cols 13, 14: patches 0 and 1.
  const GridMapping g(42, 14, 20, 7);
  RegionSet M = g.MasksToGrid(OnePixel(7, 20, 0, 9));
  EXPECT_EQ(M.RowCount(0), 1);
  EXPECT_TRUE(M.Get(0, 1));
  M = g.MasksToGrid(OnePixel(7, 20, 0, 6));
  EXPECT_TRUE(M.Get(0, 0));
  EXPECT_TRUE(M.Get(0, 1));
  EXPECT_EQ(M.RowCount(0), 2);
}

TEST(GridMapping, WrongMaskSizeIsAnError) {
  const GridMapping g(28, 28, 14, 14);
  EXPECT_THROW_WITH(g.MasksToGrid(OnePixel(10, 14, 0, 0)), "p.jpg", "10x14", "14x14");
}

}  // namespace
}  // namespace vpr
