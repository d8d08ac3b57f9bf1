// SPEC 1.4: which SuperSegments of a database image go into the PCA training sample.
#pragma once

#include <cstdint>
#include <vector>

namespace vpr {

// int(S * ratio) of the image's S descriptor rows (Python int() truncation): the first of a shuffle seeded by
// DeriveSeed(seed, image), so independent of the thread count; with ratio 1 all rows in their natural order.
std::vector<int> PcaSampleRows(int num_segments, double ratio, uint64_t seed, uint64_t image);

}  // namespace vpr
