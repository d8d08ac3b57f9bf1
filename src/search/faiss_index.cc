#include "search/faiss_index.h"

#include <faiss/IndexFlat.h>
#include <omp.h>

#include <cmath>
#include <limits>

#include "util/blas.h"
#include "util/error.h"
#include "util/thread_pool.h"

namespace vpr {

FaissFlatIndex::FaissFlatIndex(int dim, int threads) : dim_(dim), threads_(threads) {
  detail::CheckDim(dim, "FaissFlatIndex");
  if (threads < 0) ThrowConfig("FaissFlatIndex: threads must be >= 0 (0 = all cores), got {}", threads);
  index_ = std::make_unique<faiss::IndexFlatL2>(dim);
}

FaissFlatIndex::~FaissFlatIndex() = default;

int64_t FaissFlatIndex::size() const { return index_->ntotal; }

void FaissFlatIndex::Add(const float* x, int64_t n) {
  detail::CheckCount(n, "database vectors", "FaissFlatIndex::Add");
  if (n == 0) return;
  if (x == nullptr) ThrowConfig("FaissFlatIndex::Add: null data for {} vectors", n);
  detail::CheckFinite(x, n, dim_, "database vector", "FaissFlatIndex::Add");
  index_->add(n, x);
}

SearchResult FaissFlatIndex::Search(const float* q, int64_t nq, int k) const {
  detail::CheckK(k, "FaissFlatIndex::Search");
  detail::CheckCount(nq, "queries", "FaissFlatIndex::Search");
  SearchResult res = SearchResult::Padded(nq, k);
  if (nq == 0 || index_->ntotal == 0) return res;
  if (q == nullptr) ThrowConfig("FaissFlatIndex::Search: null data for {} queries", nq);
  detail::CheckFinite(q, nq, dim_, "query", "FaissFlatIndex::Search");
  const int threads = ResolveThreads(threads_);
  const int omp_before = omp_get_max_threads();
  omp_set_num_threads(threads);
  try {
    ScopedBlasThreads blas(threads);
    index_->search(nq, q, k, res.distances.data(), res.labels.data());
  } catch (...) {
    omp_set_num_threads(omp_before);
    throw;
  }
  omp_set_num_threads(omp_before);
  // faiss pads missing results with id -1 and a huge distance: use our padding value.
  for (size_t i = 0; i < res.labels.size(); ++i)
    if (res.labels[i] < 0) res.distances[i] = std::numeric_limits<float>::infinity();
  return res;
}

size_t FaissFlatIndex::StorageBytes() const { return index_->codes.size(); }

}  // namespace vpr
