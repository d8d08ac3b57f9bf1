#include "segments/grid.h"

#include <gtest/gtest.h>

#include "random_masks.h"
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

// The any-pixel rule of grid.h pixel by pixel: upsample with torch's nearest rule, patch (min(i / 14, h - 1),
// min(j / 14, w - 1)), marked when any upsampled pixel is on.
RegionSet PerPixelMasksToGrid(const ImageMasks& m, int image_w, int image_h) {
  const int gh = image_h / 14, gw = image_w / 14;
  RegionSet M(static_cast<int>(m.count()), gh * gw);
  for (size_t s = 0; s < m.count(); ++s)
    for (int i = 0; i < image_h; ++i)
      for (int j = 0; j < image_w; ++j) {
        const int r = NearestSourceIndex(i, m.height, image_h), c = NearestSourceIndex(j, m.width, image_w);
        const int patch = std::min(i / 14, gh - 1) * gw + std::min(j / 14, gw - 1);
        if (m.mask(s)[r * m.width + c]) M.Set(static_cast<int>(s), patch);
      }
  return M;
}

// What GridMapping computes: a patch is marked when any SAM pixel in the rectangle spanned by its image pixels'
// nearest sources is on. The same as the per-pixel rule when the masks are no larger than the image; for larger
// masks the rectangle also holds the SAM rows/columns that the downsampling skips.
RegionSet RectangleMasksToGrid(const ImageMasks& m, int image_w, int image_h) {
  const int gh = image_h / 14, gw = image_w / 14;
  auto span = [](int cell, int cells, int out, int in) {
    const int first = cell * 14, last = cell == cells - 1 ? out - 1 : first + 13;
    return std::pair(NearestSourceIndex(first, in, out), NearestSourceIndex(last, in, out));
  };
  RegionSet M(static_cast<int>(m.count()), gh * gw);
  for (size_t s = 0; s < m.count(); ++s)
    for (int pr = 0; pr < gh; ++pr)
      for (int pc = 0; pc < gw; ++pc) {
        const auto [r0, r1] = span(pr, gh, image_h, m.height);
        const auto [c0, c1] = span(pc, gw, image_w, m.width);
        bool any = false;
        for (int r = r0; r <= r1; ++r)
          for (int c = c0; c <= c1; ++c) any = any || m.mask(s)[r * m.width + c];
        if (any) M.Set(static_cast<int>(s), pr * gw + pc);
      }
  return M;
}

TEST(GridMapping, EqualsTheNaiveRulesOnRandomMasks) {
  struct Shape {
    int image_w, image_h, sam_w, sam_h;
  };
  // Pitts30K (34x45 grid, 1530 patches), exact x2 and non-integer ratios, masks larger than the image, grids of
  // exactly 64 / 128 patches and of more than one word per row, masks not multiples of the grid.
  const Shape shapes[] = {{640, 480, 320, 240}, {30, 14, 15, 7},    {42, 14, 20, 7},        {200, 150, 77, 61},
                          {100, 60, 130, 90},   {896, 28, 448, 14}, {14 * 70, 42, 500, 20}, {14, 14, 1, 1}};
  uint32_t seed = 1;
  for (const Shape& sh : shapes) {
    const GridMapping g(sh.image_w, sh.image_h, sh.sam_w, sh.sam_h);
    const ImageMasks m = RandomMasks(sh.sam_h, sh.sam_w, 12, seed++);
    const RegionSet M = g.MasksToGrid(m);
    const std::string shape = std::to_string(sh.image_w) + "x" + std::to_string(sh.image_h) + " from " +
                              std::to_string(sh.sam_w) + "x" + std::to_string(sh.sam_h);
    EXPECT_EQ(M, RectangleMasksToGrid(m, sh.image_w, sh.image_h)) << shape;
    if (sh.sam_w <= sh.image_w && sh.sam_h <= sh.image_h) {
      EXPECT_EQ(M, PerPixelMasksToGrid(m, sh.image_w, sh.image_h)) << shape;
    }
  }
}

}  // namespace
}  // namespace vpr
