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
//
// "ivf-gemm:NLIST:recall=R" (0 < R <= 1) chooses NPROBE from the data instead: at the first search with a given
// k, a seeded sample of database vectors (tune_rows) is searched as queries, each without itself, exactly
// (every list probed) and then at growing NPROBE, and the smallest NPROBE whose mean recall@k of the exact
// top-k is >= R is kept for every later search with that k (in a database of fewer than k + 1 vectors, the
// recall of its n - 1 other vectors). Recall grows with NPROBE (a superset of lists returns the top-k of a
// superset of candidates), so a doubling then a bisection finds it. The sample and so the choice depend only
// on the database, the seed and k, never on the queries, threads or batches. Why:
// how many lists a given recall needs depends on how clustered the descriptors are, which a spec cannot know
// (issue 8: 1/256 of the lists gave recall 1.0 on the bench's drawn descriptors, 1/4 gave 0.92 on the
// end-to-end world's).
// Memory: the database once (4 * dim + 12 bytes per vector), the centroids, and per tile of T queries about
// T * (2k + 32) * 16 bytes of bands plus block_rows * (dim + block_cols) floats per worker.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <memory>
#include <string>
#include <vector>

#include "search/flat_index.h"
#include "search/index.h"

namespace vpr {

struct IvfGemmOptions {
  int nlist = 1024;  // inverted lists (k-means centroids)
  int nprobe = 16;   // lists searched per query (ignored when recall > 0)
  double recall = 0; // > 0: NPROBE chosen for this mean recall@k on a sample (file comment); 0: nprobe fixed
  int64_t tune_rows = 1000;  // database vectors searched as queries when choosing NPROBE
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
  // Lists searched per query from now on (1..nlist); the lists themselves do not change. Turns recall
  // tuning off.
  void SetNprobe(int nprobe);
  // What a search with this k probes: NPROBE, or under recall=R the tuned count (tuning now if needed),
  // with the sample's recall at it (1 when not tuned).
  struct Probe {
    int nprobe = 0;
    double sample_recall = 1.0;
    int64_t sample_rows = 0;
  };
  Probe ProbeFor(int k) const;
  // The tuning's sample (database ids, ascending slot order) and its mean recall@k at a given NPROBE.
  std::vector<int64_t> TuningSample() const;
  double SampleRecall(int k, int nprobe) const;
  // Database vectors in each list.
  std::vector<int64_t> ListSizes() const;
  // List entries scanned by all Search calls so far (for the benchmark's GFLOP/s).
  int64_t scanned_entries() const { return scanned_.load(); }

 private:
  void Train(const float* x, int64_t n);
  void SearchTile(const float* q, int64_t nq, int k, int nprobe, float* dist, int64_t* labels) const;
  SearchResult SearchAll(const float* q, int64_t nq, int k, int nprobe) const;
  struct TuneSample {
    std::vector<float> q;        // the sampled database vectors
    std::vector<int64_t> self;   // their ids
    SearchResult exact;          // top-(k + 1), every list probed
  };
  std::vector<int64_t> SampleSlots() const;  // seeded, ascending
  TuneSample MakeTuneSample(int k) const;
  double RecallOn(const TuneSample& t, int k, int nprobe) const;
  Probe Tune(int k) const;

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
  mutable std::mutex tune_mu_;
  mutable std::map<int, Probe> tuned_;  // per k, under recall=R; cleared by Add
};

// Seeded L2 k-means of the index (file comment): k centroids (row-major k x dim) of the n rows of x, n >= k.
// Deterministic for any `threads`.
std::vector<float> L2KMeans(const float* x, int64_t n, int dim, int k, int iterations, uint64_t seed, int threads);

}  // namespace vpr
