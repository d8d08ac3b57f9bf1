#include "segments/grid.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace vpr {

int NearestSourceIndex(int dst, int in_size, int out_size) {
  // ATen's nearest_idx: identity and exact x2 are special-cased; otherwise float32 scale = in / out.
  if (out_size == in_size) return dst;
  if (out_size == 2 * in_size) return dst >> 1;
  const float scale = static_cast<float>(in_size) / static_cast<float>(out_size);
  const auto src = static_cast<int64_t>(std::floor(static_cast<float>(dst) * scale));
  return static_cast<int>(std::min<int64_t>(src, in_size - 1));
}

GridMapping::GridMapping(int image_w, int image_h, int sam_w, int sam_h, int patch)
    : image_w_(image_w), image_h_(image_h), sam_w_(sam_w), sam_h_(sam_h),
      grid_w_(image_w / patch), grid_h_(image_h / patch) {
  if (image_w < patch || image_h < patch)
    ThrowConfig("image_size {}x{} is smaller than one {}-pixel patch", image_w, image_h, patch);
  if (sam_w <= 0 || sam_h <= 0) ThrowConfig("sam_size {}x{} must be positive", sam_w, sam_h);
  auto ranges = [&](int out, int in, int grid) {
    std::vector<std::pair<int, int>> r(grid, {in, -1});
    for (int i = 0; i < out; ++i) {
      const int cell = std::min(i / patch, grid - 1);
      const int src = NearestSourceIndex(i, in, out);
      r[cell].first = std::min(r[cell].first, src);
      r[cell].second = std::max(r[cell].second, src);
    }
    return r;
  };
  // Source indices are monotone in the output index, so each patch's sources form one contiguous range.
  row_range_ = ranges(image_h, sam_h, grid_h_);
  col_range_ = ranges(image_w, sam_w, grid_w_);
}

void GridMapping::PoolInto(const uint8_t* mask, RegionSet& out, int row) const {
  // Row pooling first, over whole SAM rows (a byte OR the compiler vectorises; empty rows skipped), then
  // column pooling of the band of rows, skipped when the band is empty (most bands of most masks).
  std::vector<uint8_t> band(sam_w_);
  for (int pr = 0; pr < grid_h_; ++pr) {
    const auto [r0, r1] = row_range_[pr];
    bool band_any = false;
    for (int r = r0; r <= r1; ++r) {
      const uint8_t* src = mask + static_cast<size_t>(r) * sam_w_;
      if (!AnyNonzero(src, sam_w_)) continue;
      if (!band_any) std::fill(band.begin(), band.end(), 0);
      band_any = true;
      for (int c = 0; c < sam_w_; ++c) band[c] |= src[c];
    }
    if (!band_any) continue;
    for (int pc = 0; pc < grid_w_; ++pc) {
      const auto [c0, c1] = col_range_[pc];
      uint8_t any = 0;
      for (int c = c0; c <= c1; ++c) any |= band[c];
      if (any) out.Set(row, pr * grid_w_ + pc);
    }
  }
}

void GridMapping::CheckMaskSize(const ImageMasks& masks) const {
  if (masks.count() > 0 && (masks.height != sam_h_ || masks.width != sam_w_))
    ThrowInput("masks of image '{}' are {}x{} (HxW), expected the configured SAM size {}x{}", masks.image,
               masks.height, masks.width, sam_h_, sam_w_);
}

RegionSet GridMapping::MasksToGrid(const ImageMasks& masks) const {
  CheckMaskSize(masks);
  RegionSet M(static_cast<int>(masks.count()), num_patches());
  for (size_t s = 0; s < masks.count(); ++s) PoolInto(masks.mask(s), M, static_cast<int>(s));
  return M;
}

}  // namespace vpr
