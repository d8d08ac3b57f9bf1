#include "segments/patches.h"

#include <algorithm>
#include <string>

#include "segments/grid.h"
#include "util/error.h"

namespace vpr {

PatchLayout MakePatchLayout(int image_w, int image_h, int patch_px) {
  if (image_w < 1 || image_h < 1) ThrowConfig("patches: image size {}x{} must be positive", image_w, image_h);
  if (patch_px < 1 || patch_px > std::max(image_w, image_h))
    ThrowConfig("regions.patch_size = {}: expected 1..{} pixels for {}x{} images (paper table 7: 16, 32, 64, 128)",
                patch_px, std::max(image_w, image_h), image_w, image_h);
  PatchLayout l;
  l.image_w = image_w;
  l.image_h = image_h;
  l.patch_px = patch_px;
  l.rows = (image_h + patch_px - 1) / patch_px;
  l.cols = (image_w + patch_px - 1) / patch_px;
  return l;
}

RegionSet PatchRegions(const PatchLayout& l, int grid_h, int grid_w, int vit_patch) {
  VPR_CHECK(grid_h >= 1 && grid_w >= 1 && vit_patch >= 1, "grid {}x{} / ViT patch {}", grid_h, grid_w, vit_patch);
  RegionSet R(l.count(), grid_h * grid_w);
  auto cell = [&](int px, int grid) { return std::min(px / vit_patch, grid - 1); };
  for (int r = 0; r < l.rows; ++r) {
    const int y0 = r * l.patch_px, y1 = std::min((r + 1) * l.patch_px, l.image_h) - 1;
    for (int c = 0; c < l.cols; ++c) {
      const int x0 = c * l.patch_px, x1 = std::min((c + 1) * l.patch_px, l.image_w) - 1;
      // Pixel -> cell is monotone, so the cells of a pixel rectangle form a rectangle.
      for (int i = cell(y0, grid_h); i <= cell(y1, grid_h); ++i)
        for (int j = cell(x0, grid_w); j <= cell(x1, grid_w); ++j) R.Set(r * l.cols + c, i * grid_w + j);
    }
  }
  return R;
}

ImageMasks PatchPixelMasks(const PatchLayout& l, int mask_w, int mask_h) {
  VPR_CHECK(mask_w >= 1 && mask_h >= 1, "patch masks of size {}x{}", mask_w, mask_h);
  ImageMasks m;
  m.image = "patches";
  m.width = mask_w;
  m.height = mask_h;
  const size_t P = static_cast<size_t>(mask_w) * mask_h;
  m.bits.assign(l.count() * P, 0);
  for (int r = 0; r < l.rows; ++r)
    for (int c = 0; c < l.cols; ++c) m.keys.push_back("patch" + std::to_string(r) + "_" + std::to_string(c));
  for (int y = 0; y < mask_h; ++y) {
    const int py = NearestSourceIndex(y, l.image_h, mask_h) / l.patch_px;
    for (int x = 0; x < mask_w; ++x) {
      const int px = NearestSourceIndex(x, l.image_w, mask_w) / l.patch_px;
      m.bits[static_cast<size_t>(py * l.cols + px) * P + static_cast<size_t>(y) * mask_w + x] = 1;
    }
  }
  return m;
}

BoolMatrix PatchAdjacency(const PatchLayout& l) {
  BoolMatrix A(l.count());
  for (int r = 0; r < l.rows; ++r)
    for (int c = 0; c < l.cols; ++c)
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if (rr >= 0 && rr < l.rows && cc >= 0 && cc < l.cols) A.at(r * l.cols + c, rr * l.cols + cc) = 1;
        }
  return A;
}

}  // namespace vpr
