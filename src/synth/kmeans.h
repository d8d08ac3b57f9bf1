// The synthetic world's vocabulary fit: cosine k-means (aggregate/kmeans.h) with the world generator's own
// seeded initial rows (synth/rng.h), so that a world stays the same for a given seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "aggregate/kmeans.h"

namespace vpr::synth {

using vpr::CosineAssign;
using vpr::KMeansResult;

// x: [n, dim] rows (unit norm expected). Initial centres: k distinct rows chosen with `seed` (synth::Rng,
// stream "kmeans-init"), then vpr::CosineKMeansFromRows. Deterministic for any `threads`.
KMeansResult CosineKMeans(const float* x, size_t n, int dim, int k, int iterations, uint64_t seed, int threads);

}  // namespace vpr::synth
