// Approximate search with FLANN (libflann-dev), through its C API: FLANN's C++ headers are header-only
// templates that this project would compile itself, and the C API keeps them out of our C++20 build.
//
// Distances are FLANN's squared L2 (sum of squared differences, computed directly rather than through norms),
// so they can differ from FlatL2Index's in the last bits. Each row is re-sorted by (distance, id).
//
// Reproducibility: Debian's FLANN 1.9.2 shuffles the points before building each randomized kd-tree with a
// std::random_device seeded generator (flann/algorithms/kdtree_index.h), so "flann-kdtree" trees, and hence
// its approximate results, differ from run to run whatever seed is given. The hierarchical k-means tree
// ("flann-kmeans", k-means++ centres) draws only from the C rand() stream that FLANN seeds with `seed`, and is
// reproducible. Both are deterministic for a fixed index at any thread count (queries are independent).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "search/index.h"

namespace vpr {

struct FlannOptions {
  enum class Algorithm { kKdTree, kKMeans };
  Algorithm algorithm = Algorithm::kKdTree;
  int trees = 4;        // kd-tree: number of randomized trees
  int branching = 32;   // k-means: children per node
  int iterations = 11;  // k-means: Lloyd iterations per node
  int checks = 256;     // leaves visited per query (more = slower, closer to exact)
  int threads = 0;      // search threads (FLANN's `cores`); 0 = ResolveThreads()
  long seed = 42;       // FLANN's random_seed (see the reproducibility note above)

  void Check() const;
  // "flann-kdtree:4:256", "flann-kmeans:32:11:256"; ":seed=N" is appended when seed != 42.
  std::string Spec() const;
};

class FlannIndex : public Index {
 public:
  FlannIndex(int dim, FlannOptions options);
  ~FlannIndex() override;
  FlannIndex(const FlannIndex&) = delete;
  FlannIndex& operator=(const FlannIndex&) = delete;

  int dim() const override { return dim_; }
  int64_t size() const override { return n_; }
  // Appends and rebuilds the whole index (FLANN's trees are built once over all points).
  void Add(const float* x, int64_t n) override;
  SearchResult Search(const float* q, int64_t nq, int k) const override;
  std::string name() const override { return options_.Spec(); }
  size_t StorageBytes() const override;

 private:
  void Free();

  int dim_;
  FlannOptions options_;
  int64_t n_ = 0;
  std::vector<float> data_;  // FLANN's index points into this buffer
  void* index_ = nullptr;    // flann_index_t
};

}  // namespace vpr
