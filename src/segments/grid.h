// SAM masks -> binary masks on the DINO patch grid (SPEC section 2 step 5). The reference upsamples each
// mask to the full image size with torch's nearest interpolation (src = floor(dst * in / out) in float32,
// clamped), maps pixel (i, j) to patch (min(i // 14, h - 1), min(j // 14, w - 1)) (the centre-crop offset is
// ignored; the last patch row/column absorbs the remainder), and marks a patch when ANY pixel is on.
#pragma once

#include <utility>
#include <vector>

#include "io/caches.h"
#include "segments/regions.h"

namespace vpr {

class GridMapping {
 public:
  // image_w/h: DINO input size; sam_w/h: mask size; patch: ViT patch size (14).
  GridMapping(int image_w, int image_h, int sam_w, int sam_h, int patch = 14);
  int grid_h() const { return grid_h_; }
  int grid_w() const { return grid_w_; }
  int num_patches() const { return grid_h_ * grid_w_; }
  int sam_w() const { return sam_w_; }
  int sam_h() const { return sam_h_; }
  int image_w() const { return image_w_; }
  int image_h() const { return image_h_; }
  // Base segment masks M (S x N): one row per mask of `masks` (which must be sam_h x sam_w).
  RegionSet MasksToGrid(const ImageMasks& masks) const;
  // Throws unless every mask of `masks` is sam_h x sam_w.
  void CheckMaskSize(const ImageMasks& masks) const;
  // One mask given as sam_h x sam_w bytes, OR-pooled into row `row` of `out`.
  void PoolInto(const uint8_t* mask, RegionSet& out, int row) const;

 private:
  int image_w_, image_h_, sam_w_, sam_h_, grid_w_, grid_h_;
  // For each patch row/column, the inclusive range of SAM rows/columns whose upsampled pixels fall in it.
  std::vector<std::pair<int, int>> row_range_, col_range_;
};

// torch.nn.functional.interpolate(mode="nearest") source index for output index dst.
int NearestSourceIndex(int dst, int in_size, int out_size);

}  // namespace vpr
