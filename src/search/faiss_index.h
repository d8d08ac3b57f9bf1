// faiss::IndexFlatL2 behind our Index interface (built only when VPRBENCH_HAVE_FAISS): the reference code's
// index, kept to check FlatL2Index against and to benchmark it (bench/search_bench.cc).
// faiss computes the products with OpenBLAS' own threads and selects with OpenMP threads; Search sets both to
// the index's thread count and restores them afterwards.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "search/index.h"

namespace faiss {
struct IndexFlatL2;
}

namespace vpr {

class FaissFlatIndex : public Index {
 public:
  explicit FaissFlatIndex(int dim, int threads = 0);
  ~FaissFlatIndex() override;

  int dim() const override { return dim_; }
  int64_t size() const override;
  void Add(const float* x, int64_t n) override;
  SearchResult Search(const float* q, int64_t nq, int k) const override;
  std::string name() const override { return "faiss-flat"; }
  size_t StorageBytes() const override;

 private:
  int dim_;
  int threads_;
  std::unique_ptr<faiss::IndexFlatL2> index_;
};

}  // namespace vpr

namespace faiss {
struct Index;
}

namespace vpr {

// Approximate and compressed faiss indexes (issue 8), by spec string (search/index.h):
//   ivf-flat:NLIST:NPROBE                    inverted lists of full vectors; NPROBE lists searched per query
//   ivf-pq:NLIST:M:NBITS:NPROBE:RERANK       inverted lists of residual product-quantiser codes (M codes of NBITS
//                                            bits per vector); the top max(k, RERANK) by code distance are
//                                            re-ranked by exact distances (RERANK = 0: code distances only)
//   hnsw:M:EFC:EFS                           HNSW graph of full vectors (M links, efConstruction, efSearch)
// with an optional last field seed=N (default 42).
// Reproducible: the coarse centroids come from our seeded, thread-count independent k-means
// (aggregate/kmeans.h, 10 iterations) on a seeded sample of at most 64 * NLIST rows; the product quantiser
// from faiss's k-means (10 iterations, its seed from ours) on a seeded sample of at most 64 * 2^NBITS rows; every faiss call runs with one OpenBLAS and one OpenMP thread, our own workers
// splitting the queries into fixed tiles. HNSW inserts sequentially (faiss's parallel insertion builds a
// different graph at each thread count), so its build is single-threaded. Results therefore do not depend
// on the thread count. The first Add trains the index on the vectors it is given; later Adds only add.
// Distances: faiss's direct squared L2 for ivf-flat and hnsw, FlatL2Index's exact distance for re-ranked
// ivf-pq rows, the code distance otherwise. Rows are ordered by (distance, id).
struct FaissApproxOptions {
  enum class Kind { kIvfFlat, kIvfPq, kHnsw };
  Kind kind = Kind::kIvfFlat;
  int nlist = 1024, nprobe = 16;      // ivf-*
  int m = 64, nbits = 8, rerank = 0;  // ivf-pq: sub-quantisers, bits per code, re-ranked short list
  int hnsw_m = 32, ef_construction = 40, ef_search = 64;
  long seed = 42;
  int threads = 0;           // 0 = ResolveThreads()
  int64_t query_tile = 256;  // queries per faiss call (bounds memory; never changes results)
  void Check(int dim) const;  // ConfigError naming the field and the spec
  std::string Spec() const;
};

class FaissApproxIndex : public Index {
 public:
  FaissApproxIndex(int dim, FaissApproxOptions options);
  ~FaissApproxIndex() override;

  int dim() const override { return dim_; }
  int64_t size() const override { return n_; }
  void Add(const float* x, int64_t n) override;
  SearchResult Search(const float* q, int64_t nq, int k) const override;
  std::string name() const override { return options_.Spec(); }
  // Vectors or codes, ids, coarse centroids and codebooks, graph links; not the re-ranking copy of the
  // database (ivf-pq with RERANK > 0 keeps one: the run's database descriptors).
  size_t StorageBytes() const override;

 private:
  void Train(const float* x, int64_t n);
  void SearchTile(const float* q, int64_t nq, int k, float* dist, int64_t* labels) const;

  int dim_;
  FaissApproxOptions options_;
  int64_t n_ = 0;
  std::unique_ptr<faiss::Index> quantizer_, index_;
  std::vector<float> rerank_, rerank_norms_;  // ivf-pq with RERANK > 0: the database and its squared norms
};

}  // namespace vpr
