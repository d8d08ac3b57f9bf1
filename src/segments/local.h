// "Local features" regions (supplementary table 9, "local vs segment vs global"): per image S grid cells drawn
// uniformly at random without replacement, each cell one region (its patch feature is the segment descriptor).
// Seeded per (seed, split, image index) with util/splitmix.h (no std:: distribution, so
// the cells are the same on every platform and at any thread count). S >= N takes every cell. Regions are in
// ascending cell order.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "segments/regions.h"

namespace vpr {

std::vector<int> SampleLocalCells(int num_cells, int count, uint64_t seed, const std::string& split,
                                  int64_t image_index);
RegionSet LocalRegions(int num_cells, int count, uint64_t seed, const std::string& split, int64_t image_index);

// regions.count = auto: the dataset's average number of segments (masks) per image, rounded half up, >= 1
// (0 images -> 1).
int AverageSegmentsPerImage(const std::vector<int64_t>& masks_per_image);

}  // namespace vpr
