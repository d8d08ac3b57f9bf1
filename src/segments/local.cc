#include "segments/local.h"

#include <algorithm>

#include "util/error.h"
#include "util/splitmix.h"

namespace vpr {

std::vector<int> SampleLocalCells(int num_cells, int count, uint64_t seed, const std::string& split,
                                  int64_t image_index) {
  if (count < 1) ThrowConfig("regions.count = {} for local regions: expected >= 1 or auto", count);
  VPR_CHECK(num_cells >= 0, "{} grid cells", num_cells);
  SplitMix rng(seed, "local:" + split, static_cast<uint64_t>(image_index));
  const std::vector<int64_t> drawn = rng.Sample(num_cells, count);
  std::vector<int> cells(drawn.begin(), drawn.end());
  std::sort(cells.begin(), cells.end());
  return cells;
}

RegionSet LocalRegions(int num_cells, int count, uint64_t seed, const std::string& split, int64_t image_index) {
  const std::vector<int> cells = SampleLocalCells(num_cells, count, seed, split, image_index);
  RegionSet R(static_cast<int>(cells.size()), num_cells);
  for (size_t s = 0; s < cells.size(); ++s) R.Set(static_cast<int>(s), cells[s]);
  return R;
}

int AverageSegmentsPerImage(const std::vector<int64_t>& masks_per_image) {
  if (masks_per_image.empty()) return 1;
  int64_t total = 0;
  for (int64_t n : masks_per_image) total += n;
  const auto n = static_cast<int64_t>(masks_per_image.size());
  return static_cast<int>(std::max<int64_t>(1, (2 * total + n) / (2 * n)));
}

}  // namespace vpr
