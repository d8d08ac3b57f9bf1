// Exact flat L2 index (SPEC section 2 step 8; the reference uses faiss IndexFlatL2).
//
// Distances are those of faiss 1.7.3 for batches of queries, as the reference ran it (fixture README, "Parity
// notes" 5): d(x, y) = (|x|^2 + |y|^2) - 2 x.y in float32, clamped at 0, where the squared norms are float
// products summed in double and rounded to float (faiss's fvec_norm_L2sqr, the reference code in Debian's
// build) and x.y is what the reference BLAS (netlib sgemm) computes: float products added in index order, no
// FMA. Equal distances are ordered by ascending database id. Each returned distance is a function of (x, y)
// alone, so results do not depend on tiles, threads, query batches or where a vector sits in the database.
//
// How it is fast: for each (query tile x database tile) one cblas_sgemm (OpenBLAS) writes inner products to a
// per-worker buffer and a per-row band (search/topk.h) absorbs the block, keeping every candidate whose BLAS
// distance is within a rigorous rounding-error margin of the running k-th smallest; at the end the few
// survivors per query are recomputed exactly as above and the top-k is taken by (distance, id). OpenBLAS'
// blocked kernels round differently depending on where an element sits in a block, which is why they only
// screen. Tiles run on our own threads (util/thread_pool.h) with OpenBLAS forced to 1 thread.
// Memory: query_tile * db_tile floats per worker + the bands of at most max_active_queries queries + the
// nq * k result.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "search/index.h"

namespace vpr {

struct FlatIndexOptions {
  // Worker threads; 0 = ResolveThreads() ($VPRBENCH_THREADS, else all cores). Never changes results.
  int threads = 0;
  // Queries per GEMM block (rows of the inner-product block). Never changes results.
  int64_t query_tile = 512;
  // Database vectors per GEMM block (columns of the inner-product block). Never changes results.
  int64_t db_tile = 2048;
  // Queries whose candidate bands are alive at once (rounded up to whole query tiles); bounds selection
  // memory to about max_active_queries * 2k * 16 bytes (fewer queries are active when k is so large that this
  // would exceed 256 MiB). Never changes results.
  int64_t max_active_queries = 8192;

  // Throws ConfigError naming the field and value.
  void Check() const;
};

class FlatL2Index : public Index {
 public:
  explicit FlatL2Index(int dim, FlatIndexOptions options = {});

  int dim() const override { return dim_; }
  int64_t size() const override { return n_; }
  void Add(const float* x, int64_t n) override;
  SearchResult Search(const float* q, int64_t nq, int k) const override;
  std::string name() const override { return "flat"; }
  size_t StorageBytes() const override;

  const FlatIndexOptions& options() const { return options_; }
  // The stored database (row-major size() x dim()) and its squared norms.
  const std::vector<float>& vectors() const { return data_; }
  const std::vector<float>& norms() const { return norms_; }

 private:
  int dim_;
  FlatIndexOptions options_;
  int64_t n_ = 0;
  float max_norm_ = 0.0f;  // largest squared norm in the database (sets the screening margin)
  std::vector<float> data_;
  std::vector<float> norms_;
};

// Squared L2 norms of n rows of length dim, as faiss 1.7.3's fvec_norm_L2sqr: float products summed in
// double in index order, rounded to float.
void SquaredNorms(const float* x, int64_t n, int dim, float* out);

// x.y as the reference BLAS computes it: float products added in index order (no FMA).
float ReferenceDot(const float* x, const float* y, int dim);

// The distance of the file comment from the two squared norms and ReferenceDot: (x_norm + y_norm) - 2 dot,
// clamped at 0. Out of line: its file is compiled with -ffp-contract=off so that no FMA changes the rounding.
float ReferenceL2(float x_norm, float y_norm, float dot);

}  // namespace vpr
