// Cosine k-means, the way the AnyLoc / SegVLAD vocabularies were fitted (fast_pytorch_kmeans in cosine mode,
// SPEC 1.3): assignment by the largest cosine to the normalised centres, update = mean of the assigned rows
// (not re-normalised, hence row norms below 1).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vpr::synth {

struct KMeansResult {
  std::vector<float> centres;  // [k, dim]
  std::vector<int64_t> sizes;  // rows per cluster after the last assignment
  int iterations = 0;
};

// x: [n, dim] rows (unit norm expected). Initial centres: k distinct rows chosen with `seed`. A cluster that
// becomes empty is re-seeded with the row worst represented by the current centres (lowest best cosine), so
// the result has no empty clusters (when n >= k). Deterministic for any `threads`.
KMeansResult CosineKMeans(const float* x, size_t n, int dim, int k, int iterations, uint64_t seed, int threads);

// Label of every row (argmax of <x, c / |c|>, first index on ties); optionally the gap between the best and
// the second-best cosine (margin) and the best cosine itself (best). Rows are processed in fixed blocks, so
// results do not depend on `threads`.
std::vector<int> CosineAssign(const float* x, size_t n, int dim, const float* centres, int k, int threads,
                              std::vector<float>* margin = nullptr, std::vector<float>* best = nullptr);

}  // namespace vpr::synth
