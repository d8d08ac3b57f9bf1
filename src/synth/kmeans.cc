#include "synth/kmeans.h"

#include "synth/rng.h"
#include "util/error.h"

namespace vpr::synth {

KMeansResult CosineKMeans(const float* x, size_t n, int dim, int k, int iterations, uint64_t seed, int threads) {
  VPR_CHECK(n >= static_cast<size_t>(k), "cosine k-means needs at least k = {} rows, got {}", k, n);
  Rng rng(seed, "kmeans-init");
  const auto init = rng.Sample(n, static_cast<uint64_t>(k));
  // Sample() is sorted; shuffle so that centre order does not follow row order.
  std::vector<uint64_t> rows(init.begin(), init.end());
  rng.Shuffle(rows);
  return CosineKMeansFromRows(x, n, dim, rows, iterations, threads);
}

}  // namespace vpr::synth
