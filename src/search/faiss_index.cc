#include "search/faiss_index.h"

#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVFFlat.h>
#include <faiss/IndexIVFPQ.h>
#include <faiss/utils/random.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "aggregate/kmeans.h"
#include "search/flat_index.h"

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

// ---------------------------------------------------------------------------------------------------------
// Approximate indexes

namespace vpr {

using FaissId = faiss::Index::idx_t;

void FaissApproxOptions::Check(int dim) const {
  const std::string spec = Spec();
  auto positive = [&](int v, const char* field) {
    if (v < 1) ThrowConfig("index spec '{}': {} must be >= 1, got {}", spec, field, v);
  };
  if (threads < 0) ThrowConfig("index spec '{}': threads must be >= 0 (0 = all cores), got {}", spec, threads);
  if (query_tile < 1) ThrowConfig("index spec '{}': query_tile must be >= 1, got {}", spec, query_tile);
  if (kind == Kind::kHnsw) {
    positive(hnsw_m, "M");
    positive(ef_construction, "EFC");
    positive(ef_search, "EFS");
    return;
  }
  positive(nlist, "NLIST");
  positive(nprobe, "NPROBE");
  if (nprobe > nlist) ThrowConfig("index spec '{}': NPROBE = {} exceeds NLIST = {}", spec, nprobe, nlist);
  if (kind == Kind::kIvfPq) {
    positive(m, "M");
    if (dim % m != 0) ThrowConfig("index spec '{}': M = {} does not divide the dimension {}", spec, m, dim);
    if (nbits < 1 || nbits > 16) ThrowConfig("index spec '{}': NBITS must be 1..16, got {}", spec, nbits);
    if (rerank < 0) ThrowConfig("index spec '{}': RERANK must be >= 0, got {}", spec, rerank);
  }
}

std::string FaissApproxOptions::Spec() const {
  std::string s;
  switch (kind) {
    case Kind::kIvfFlat: s = fmt::format("ivf-flat:{}:{}", nlist, nprobe); break;
    case Kind::kIvfPq: s = fmt::format("ivf-pq:{}:{}:{}:{}:{}", nlist, m, nbits, nprobe, rerank); break;
    case Kind::kHnsw: s = fmt::format("hnsw:{}:{}:{}", hnsw_m, ef_construction, ef_search); break;
  }
  return seed == 42 ? s : s + fmt::format(":seed={}", seed);
}

FaissApproxIndex::FaissApproxIndex(int dim, FaissApproxOptions options) : dim_(dim), options_(options) {
  detail::CheckDim(dim, "FaissApproxIndex");
  options_.Check(dim);
}

FaissApproxIndex::~FaissApproxIndex() = default;

namespace {

// OpenMP's thread count of the calling thread set to 1 for a scope (faiss parallelises with OpenMP).
class ScopedOmpThreads {
 public:
  ScopedOmpThreads() : before_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~ScopedOmpThreads() { omp_set_num_threads(before_); }

 private:
  int before_;
};

// min(n, cap) distinct rows of [0, n), drawn with a seeded partial Fisher-Yates shuffle, in ascending order.
std::vector<int64_t> SampleRows(int64_t n, int64_t cap, uint64_t seed) {
  std::vector<int64_t> all(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) all[i] = i;
  if (cap >= n) return all;
  std::mt19937_64 rng(seed);
  for (int64_t i = 0; i < cap; ++i) std::swap(all[i], all[i + static_cast<int64_t>(rng() % uint64_t(n - i))]);
  all.resize(static_cast<size_t>(cap));
  std::sort(all.begin(), all.end());
  return all;
}

}  // namespace

void FaissApproxIndex::Train(const float* x, int64_t n) {
  const FaissApproxOptions& o = options_;
  const int threads = ResolveThreads(o.threads);
  if (o.kind == FaissApproxOptions::Kind::kHnsw) {
    auto h = std::make_unique<faiss::IndexHNSWFlat>(dim_, o.hnsw_m);
    h->hnsw.efConstruction = o.ef_construction;
    h->hnsw.efSearch = o.ef_search;
    h->hnsw.rng = faiss::RandomGenerator(o.seed);
    index_ = std::move(h);
    return;
  }
  if (n < o.nlist)
    ThrowInput("index '{}': {} database vectors cannot train {} inverted lists", o.Spec(), n, o.nlist);
  const std::vector<int64_t> rows = SampleRows(n, int64_t{64} * o.nlist, static_cast<uint64_t>(o.seed));
  std::vector<float> sample(rows.size() * static_cast<size_t>(dim_));
  for (size_t i = 0; i < rows.size(); ++i) std::copy_n(x + rows[i] * dim_, dim_, sample.data() + i * dim_);
  const KMeansResult km =
      CosineKMeans(sample.data(), rows.size(), dim_, o.nlist, 10, static_cast<uint64_t>(o.seed), threads);
  auto q = std::make_unique<faiss::IndexFlatL2>(dim_);
  q->add(o.nlist, km.centres.data());
  if (o.kind == FaissApproxOptions::Kind::kIvfFlat) {
    index_ = std::make_unique<faiss::IndexIVFFlat>(q.get(), dim_, o.nlist);
  } else {
    if (n < (int64_t{1} << o.nbits))
      ThrowInput("index '{}': {} database vectors cannot train {} codes per sub-quantiser", o.Spec(), n,
                 int64_t{1} << o.nbits);
    auto pq = std::make_unique<faiss::IndexIVFPQ>(q.get(), dim_, o.nlist, o.m, o.nbits);
    pq->pq.cp.seed = static_cast<int>(o.seed);
    pq->pq.cp.min_points_per_centroid = 1;  // small databases train on what they have, without warnings
    pq->pq.cp.niter = 10;
    // The codebooks on their own seeded sample of up to 64 rows per code.
    const std::vector<int64_t> pq_rows = SampleRows(n, int64_t{64} << o.nbits, static_cast<uint64_t>(o.seed) + 1);
    std::vector<float> pq_sample(pq_rows.size() * static_cast<size_t>(dim_));
    for (size_t i = 0; i < pq_rows.size(); ++i) std::copy_n(x + pq_rows[i] * dim_, dim_, pq_sample.data() + i * dim_);
    pq->train(static_cast<FaissId>(pq_rows.size()), pq_sample.data());
    pq->nprobe = o.nprobe;
    index_ = std::move(pq);
  }
  static_cast<faiss::IndexIVF*>(index_.get())->nprobe = o.nprobe;
  quantizer_ = std::move(q);
}

void FaissApproxIndex::Add(const float* x, int64_t n) {
  detail::CheckCount(n, "database vectors", "FaissApproxIndex::Add");
  if (n == 0) return;
  if (x == nullptr) ThrowConfig("FaissApproxIndex::Add: null data for {} vectors", n);
  detail::CheckFinite(x, n, dim_, "database vector", "FaissApproxIndex::Add");
  ScopedBlasThreads blas(1);
  ScopedOmpThreads omp;
  if (!index_) Train(x, n);
  if (options_.kind == FaissApproxOptions::Kind::kHnsw) {
    index_->add(n, x);  // sequential insertion (see the header)
  } else {
    // Coarse assignment in fixed tiles on our workers, then faiss's (deterministic) list filling.
    std::vector<FaissId> list(static_cast<size_t>(n));
    const int64_t tile = 4096;
    ParallelFor(static_cast<size_t>((n + tile - 1) / tile), ResolveThreads(options_.threads), [&](size_t t, int) {
      ScopedOmpThreads worker_omp;
      const int64_t b = static_cast<int64_t>(t) * tile, e = std::min(n, b + tile);
      quantizer_->assign(e - b, x + b * dim_, list.data() + b);
    });
    static_cast<faiss::IndexIVF*>(index_.get())->add_core(n, x, nullptr, list.data());
  }
  if (options_.kind == FaissApproxOptions::Kind::kIvfPq && options_.rerank > 0) {
    rerank_.insert(rerank_.end(), x, x + n * dim_);
    rerank_norms_.resize(static_cast<size_t>(n_ + n));
    SquaredNorms(x, n, dim_, rerank_norms_.data() + n_);
  }
  n_ += n;
}

void FaissApproxIndex::SearchTile(const float* q, int64_t nq, int k, float* dist, int64_t* labels) const {
  const bool rerank = options_.kind == FaissApproxOptions::Kind::kIvfPq && options_.rerank > 0;
  const int kk = rerank ? std::max(k, options_.rerank) : k;
  std::vector<float> d(static_cast<size_t>(nq * kk));
  std::vector<FaissId> ids(static_cast<size_t>(nq * kk));
  index_->search(nq, q, kk, d.data(), ids.data());
  std::vector<std::pair<float, int64_t>> row;
  for (int64_t i = 0; i < nq; ++i) {
    row.clear();
    const float* qi = q + i * dim_;
    float qn = 0;
    if (rerank) SquaredNorms(qi, 1, dim_, &qn);
    for (int j = 0; j < kk; ++j) {
      const int64_t id = ids[i * kk + j];
      if (id < 0) continue;
      const float dd = rerank ? ReferenceL2(qn, rerank_norms_[id], ReferenceDot(qi, rerank_.data() + id * dim_, dim_))
                              : d[i * kk + j];
      row.emplace_back(dd, id);
    }
    std::sort(row.begin(), row.end());
    for (int j = 0; j < k && j < static_cast<int>(row.size()); ++j) {
      dist[i * k + j] = row[j].first;
      labels[i * k + j] = row[j].second;
    }
  }
}

SearchResult FaissApproxIndex::Search(const float* q, int64_t nq, int k) const {
  detail::CheckK(k, "FaissApproxIndex::Search");
  detail::CheckCount(nq, "queries", "FaissApproxIndex::Search");
  SearchResult res = SearchResult::Padded(nq, k);
  if (nq == 0 || n_ == 0) return res;
  if (q == nullptr) ThrowConfig("FaissApproxIndex::Search: null data for {} queries", nq);
  detail::CheckFinite(q, nq, dim_, "query", "FaissApproxIndex::Search");
  ScopedBlasThreads blas(1);
  const int64_t tile = options_.query_tile;
  ParallelFor(static_cast<size_t>((nq + tile - 1) / tile), ResolveThreads(options_.threads), [&](size_t t, int) {
    ScopedOmpThreads omp;
    const int64_t b = static_cast<int64_t>(t) * tile, e = std::min(nq, b + tile);
    SearchTile(q + b * dim_, e - b, k, res.distances.data() + b * k, res.labels.data() + b * k);
  });
  return res;
}

size_t FaissApproxIndex::StorageBytes() const {
  if (!index_) return 0;
  const size_t n = static_cast<size_t>(n_), d = static_cast<size_t>(dim_);
  if (options_.kind == FaissApproxOptions::Kind::kHnsw) {
    const auto* h = static_cast<const faiss::IndexHNSWFlat*>(index_.get());
    return n * d * sizeof(float) + h->hnsw.neighbors.size() * sizeof(faiss::HNSW::storage_idx_t) +
           (h->hnsw.offsets.size() + h->hnsw.levels.size()) * sizeof(int64_t);
  }
  const auto* ivf = static_cast<const faiss::IndexIVF*>(index_.get());
  size_t bytes = n * (ivf->code_size + sizeof(FaissId)) + static_cast<size_t>(options_.nlist) * d * sizeof(float);
  if (options_.kind == FaissApproxOptions::Kind::kIvfPq)
    bytes += static_cast<const faiss::IndexIVFPQ*>(index_.get())->pq.centroids.size() * sizeof(float);
  return bytes;
}

}  // namespace vpr
