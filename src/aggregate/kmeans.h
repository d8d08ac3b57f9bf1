// Cosine k-means, the way the AnyLoc / SegVLAD vocabularies were fitted (fast_pytorch_kmeans in cosine mode,
// SPEC 1.3): assignment by the largest cosine to the normalised centres, update = mean of the assigned rows
// (not re-normalised, hence row norms below 1). Used by the vocabulary builder (aggregate/vocab_build.h) and
// by the synthetic world generator (synth/kmeans.h chooses its own initial rows).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vpr {

struct KMeansResult {
  std::vector<float> centres;  // [k, dim]
  std::vector<int64_t> sizes;  // rows per cluster after the last assignment
  int iterations = 0;
};

// x: [n, dim] rows (unit norm expected); init_rows: k distinct row indices, the initial centres in that order.
// A cluster that becomes empty is re-seeded with the row worst represented by the current centres (lowest
// best cosine), so the result has no empty clusters (when n >= k). Deterministic for any `threads`.
KMeansResult CosineKMeansFromRows(const float* x, size_t n, int dim, const std::vector<uint64_t>& init_rows,
                                  int iterations, int threads);

// Seeded: the initial rows are k distinct rows drawn with util/splitmix.h from `seed`.
KMeansResult CosineKMeans(const float* x, size_t n, int dim, int k, int iterations, uint64_t seed, int threads);

// Label of every row (argmax of <x, c / |c|>, first index on ties); optionally the gap between the best and
// the second-best cosine (margin) and the best cosine itself (best). Rows are processed in fixed blocks, so
// results do not depend on `threads`.
std::vector<int> CosineAssign(const float* x, size_t n, int dim, const float* centres, int k, int threads,
                              std::vector<float>* margin = nullptr, std::vector<float>* best = nullptr);

}  // namespace vpr
