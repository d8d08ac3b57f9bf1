// Square patches as regions (paper section 5.4, table 7: "patch vs segments", P = 16, 32, 64, 128 pixels at the
// image resolution). The image (the DINO input, W x H) is tiled from the top-left corner into ceil(H / P) x
// ceil(W / P) patches; the last row / column of patches is cut by the image border (smaller, never dropped).
// Patch r * cols + c covers pixels [r P, min((r + 1) P, H)) x [c P, min((c + 1) P, W)).
// On the feature grid a patch owns every cell that any of its pixels maps to, with the rule of segments/grid.h
// (pixel (y, x) -> cell (min(y / 14, h - 1), min(x / 14, w - 1))), so patches are "masks at image resolution"
// pooled exactly like SAM masks (tested against GridMapping on the materialised masks).
// Adjacency (for an optional order expansion; table 7 uses none): the 8-neighbourhood on the patch grid plus
// self, so binarise(A^o) = patches within Chebyshev distance o on the patch grid.
#pragma once

#include "io/caches.h"
#include "segments/regions.h"

namespace vpr {

struct PatchLayout {
  int image_w = 0, image_h = 0, patch_px = 0;
  int rows = 0, cols = 0;  // patches per column / row
  int count() const { return rows * cols; }
};

// ConfigError naming regions.patch_size for P < 1 or P larger than the image.
PatchLayout MakePatchLayout(int image_w, int image_h, int patch_px);

// The patches on the grid_h x grid_w feature grid of `vit_patch` pixels (any-pixel rule above).
RegionSet PatchRegions(const PatchLayout& layout, int grid_h, int grid_w, int vit_patch = 14);

// The patches as 0/1 pixel masks at mask_w x mask_h (keys "patch{r}_{c}"): at the image resolution they are the
// exact pixel sets; at another resolution each mask pixel takes the value of the image pixel it nearest-maps to
// (the inverse of the SAM -> image resize). Memory: count() * mask_w * mask_h bytes.
ImageMasks PatchPixelMasks(const PatchLayout& layout, int mask_w, int mask_h);

// 8-neighbourhood + self on the patch grid.
BoolMatrix PatchAdjacency(const PatchLayout& layout);

}  // namespace vpr
