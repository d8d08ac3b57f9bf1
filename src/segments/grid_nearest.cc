#include "segments/grid_nearest.h"

#include "segments/grid.h"
#include "util/error.h"

namespace vpr {

RegionSet MasksToGridNearest(const ImageMasks& masks, int grid_h, int grid_w) {
  if (grid_h < 1 || grid_w < 1) ThrowConfig("feature grid {}x{} must be at least 1x1", grid_h, grid_w);
  RegionSet M(static_cast<int>(masks.count()), grid_h * grid_w);
  for (size_t s = 0; s < masks.count(); ++s) {
    const uint8_t* m = masks.mask(s);
    for (int i = 0; i < grid_h; ++i) {
      const int r = NearestSourceIndex(i, masks.height, grid_h);
      for (int j = 0; j < grid_w; ++j)
        if (m[static_cast<size_t>(r) * masks.width + NearestSourceIndex(j, masks.width, grid_w)])
          M.Set(static_cast<int>(s), i * grid_w + j);
    }
  }
  return M;
}

}  // namespace vpr
