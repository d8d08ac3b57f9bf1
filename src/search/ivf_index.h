// Our own inverted-file index, spec "ivf-gemm:NLIST:NPROBE" (optional last field seed=N, default 42), whose
// list scans are blocked matrix products (issue 8: faiss 1.7.3 scans its lists at ~0.6 GFLOP/s per thread).
//
// Build (first Add): a seeded L2 k-means (10 Lloyd iterations, random distinct initial rows, an empty cluster
// re-seeded with the worst-represented sample row) on a seeded sample of at most 64 * NLIST database rows
// gives NLIST centroids; every database vector goes to the list of its nearest centroid. A list holds its
// vectors contiguously (float32, ascending id), their squared norms and their original ids. Later Adds only
// add to the lists.
//
// Search, per tile of queries: each query's NPROBE nearest centroids (exact search over the centroids,
// search/flat_index.h); then, for every list, the queries probing it are gathered into blocks and each block
// is multiplied against the whole list with one sgemm, screening candidates into per-query bands as the flat
// index does (search/screening.h); at the end each query's survivors get the flat index's exact distances and
// the top-k is taken by (distance, id). So a returned distance is exactly FlatL2Index's, equal distances come
// by ascending id, NPROBE = NLIST returns what "flat" returns, and nothing depends on threads, tiles or query
// batches. Rows whose probed lists hold fewer than k vectors are padded (SearchResult).
// Memory: the database once (4 * dim + 12 bytes per vector), the centroids, and per tile of T queries about
// T * (2k + 32) * 16 bytes of bands plus block_rows * (dim + block_cols) floats per worker.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "search/flat_index.h"
#include "search/index.h"

namespace vpr {

struct IvfGemmOptions {
  int nlist = 1024;  // inverted lists (k-means centroids)
  int nprobe = 16;   // lists searched per query
  long seed = 42;
  // Worker threads; 0 = ResolveThreads(). Never changes results (nor do the sizes below).
  int threads = 0;
  // Queries assigned and scanned together: larger tiles give larger blocks per list (closer to the sgemm
  // rate) and more band memory.
  int64_t query_tile = 65536;
  int64_t block_rows = 256;   // queries per product against a list
  int64_t block_cols = 4096;  // list entries per product
  // Throws ConfigError naming the spec and the field.
  void Check() const;
  std::string Spec() const;
};

class IvfGemmIndex : public Index {
 public:
  IvfGemmIndex(int dim, IvfGemmOptions options);
  ~IvfGemmIndex() override;

  int dim() const override { return dim_; }
  int64_t size() const override { return n_; }
  void Add(const float* x, int64_t n) override;
  SearchResult Search(const float* q, int64_t nq, int k) const override;
  std::string name() const override { return options_.Spec(); }
  // Vectors, norms, ids, centroids and their norms.
  size_t StorageBytes() const override;

  const IvfGemmOptions& options() const { return options_; }
  // Lists searched per query from now on (1..nlist); the lists themselves do not change.
  void SetNprobe(int nprobe);
  // Database vectors in each list.
  std::vector<int64_t> ListSizes() const;
  // List entries scanned by all Search calls so far (for the benchmark's GFLOP/s).
  int64_t scanned_entries() const { return scanned_.load(); }

 private:
  void Train(const float* x, int64_t n);
  void SearchTile(const float* q, int64_t nq, int k, float* dist, int64_t* labels) const;

  int dim_;
  IvfGemmOptions options_;
  int64_t n_ = 0;
  std::unique_ptr<FlatL2Index> quantizer_;  // the centroids
  // Lists back to back: list l holds slots [offsets_[l], offsets_[l + 1]).
  std::vector<int64_t> offsets_;
  std::vector<float> vectors_, norms_;  // per slot
  std::vector<int64_t> ids_;            // per slot: the database id
  float max_norm_ = 0.0f;               // largest squared norm (screening margin)
  mutable std::atomic<int64_t> scanned_{0};
};

// Seeded L2 k-means of the index (file comment): k centroids (row-major k x dim) of the n rows of x, n >= k.
// Deterministic for any `threads`.
std::vector<float> L2KMeans(const float* x, int64_t n, int dim, int k, int iterations, uint64_t seed, int threads);

}  // namespace vpr
