#include "search/flat_index.h"

#include <cblas.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <span>

#include "search/screening.h"
#include "search/topk.h"
#include "util/blas.h"
#include "util/error.h"
#include "util/thread_pool.h"

namespace vpr {
namespace {

constexpr int64_t kMaxBlockFloats = int64_t{1} << 28;  // 1 GiB inner-product buffer per worker

int64_t CeilDiv(int64_t a, int64_t b) { return (a + b - 1) / b; }

// Per-worker buffers of the search (reused across blocks).
struct WorkerScratch {
  std::vector<float> ip;  // query_tile x db_tile inner products
  detail::ScanScratch scan;
};

}  // namespace

namespace detail {

// Screening margin of a query with squared norm qn: twice a bound on |BLAS distance - reference distance|,
// plus the rounding of (k-th distance + margin). Both inner products are sums of `dim` float products, each
// within gamma_dim * sum|x_i y_i| <= gamma_dim * |x||y| <= gamma_dim * (qn + yn) / 2 of the exact value whatever
// the summation order or FMA use (Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., 3.1);
// the two final subtractions add at most 2u * 2 (qn + yn). So |d_blas - d_ref| <= E = (2 gamma + 4u)(qn + yn),
// and every true top-k member has d_blas <= (k-th smallest d_blas) + 2E (topk.h keeps exactly those).
float ScreeningMargin(int dim, float qn, float max_yn) {
  const double u = std::ldexp(1.0, -24);
  const double gamma = dim * u / (1.0 - dim * u);
  const double s = (static_cast<double>(qn) + static_cast<double>(max_yn)) * (1.0 + 4.0 * u);
  const double margin = (4.0 * gamma + 16.0 * u) * s * 1.01;
  float m = static_cast<float>(margin);
  if (static_cast<double>(m) < margin) m = std::nextafter(m, std::numeric_limits<float>::infinity());
  return m;
}

// Bit t is set when candidate t of the 16 starting at db_norms / ip passes `bound` (a negative distance passes
// like its clamped 0 would). 2 * ip is computed as ip + ip, which is exact either way.
static inline unsigned PassMask16(float qnorm, const float* db_norms, const float* ip, float bound) {
  unsigned mask = 0;
#if defined(__SSE2__)
  const __m128 q = _mm_set1_ps(qnorm), b = _mm_set1_ps(bound);
  for (int t = 0; t < 16; t += 4) {
    const __m128 p = _mm_loadu_ps(ip + t);
    const __m128 d = _mm_sub_ps(_mm_add_ps(q, _mm_loadu_ps(db_norms + t)), _mm_add_ps(p, p));
    mask |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(d, b))) << t;
  }
#else
  for (int t = 0; t < 16; ++t) mask |= static_cast<unsigned>((qnorm + db_norms[t] - 2.0f * ip[t]) <= bound) << t;
#endif
  return mask;
}

// Absorbs one row of an inner-product block into the row's band. The first block a row sees goes in whole
// (one selection over it sets a tight bound at once); after that nearly every candidate fails the bound test,
// so 16 candidates at a time are tested with vector compares and only those that pass are visited.
void ScanRow(TopKRows& topk, int64_t row, float qnorm, const float* db_norms, const float* ip, int64_t nb, int64_t id0,
             ScanScratch& scratch) {
  if (topk.bound(row) == std::numeric_limits<float>::infinity()) {
    std::vector<float>& d = scratch.dist;
    d.resize(static_cast<size_t>(nb));
    for (int64_t j = 0; j < nb; ++j) {
      const float v = qnorm + db_norms[j] - 2.0f * ip[j];
      d[static_cast<size_t>(j)] = v < 0.0f ? 0.0f : v;
    }
    topk.PushBlock(row, d.data(), nb, id0, scratch.select);
    return;
  }
  float bound = topk.bound(row);
  auto visit = [&](int64_t t) {
    float d = qnorm + db_norms[t] - 2.0f * ip[t];
    if (d < 0.0f) d = 0.0f;
    if (d <= bound) {  // re-tested: the bound may have dropped since the chunk test
      topk.Push(row, d, id0 + t);
      bound = topk.bound(row);
    }
  };
  int64_t j = 0;
  for (; j + 16 <= nb; j += 16)
    for (unsigned mask = PassMask16(qnorm, db_norms + j, ip + j, bound); mask != 0; mask &= mask - 1)
      visit(j + std::countr_zero(mask));
  for (; j < nb; ++j) visit(j);
}

// Replaces the screening distances of `cands` by reference distances to query x. Each lane of a vector holds
// one candidate's sum, still formed in index order with separate multiply and add; eight candidates (two
// independent chains) are in flight to hide the latency of the additions.
void RecomputeReference(const float* x, float qn, const float* db, const float* db_norms, int dim,
                        std::span<Neighbor> cands) {
  size_t i = 0;
#if defined(__SSE2__)
  for (; i + 8 <= cands.size(); i += 8) {
    const float* y[8];
    for (int t = 0; t < 8; ++t) y[t] = db + cands[i + t].id * dim;
    __m128 acc0 = _mm_setzero_ps(), acc1 = _mm_setzero_ps();
    int l = 0;
    for (; l + 4 <= dim; l += 4) {
      __m128 a0 = _mm_loadu_ps(y[0] + l), a1 = _mm_loadu_ps(y[1] + l), a2 = _mm_loadu_ps(y[2] + l),
             a3 = _mm_loadu_ps(y[3] + l);
      __m128 b0 = _mm_loadu_ps(y[4] + l), b1 = _mm_loadu_ps(y[5] + l), b2 = _mm_loadu_ps(y[6] + l),
             b3 = _mm_loadu_ps(y[7] + l);
      _MM_TRANSPOSE4_PS(a0, a1, a2, a3);  // a_u = (y0[l+u], y1[l+u], y2[l+u], y3[l+u])
      _MM_TRANSPOSE4_PS(b0, b1, b2, b3);
      const __m128 x0 = _mm_set1_ps(x[l]), x1 = _mm_set1_ps(x[l + 1]), x2 = _mm_set1_ps(x[l + 2]),
                   x3 = _mm_set1_ps(x[l + 3]);
      acc0 = _mm_add_ps(acc0, _mm_mul_ps(x0, a0));
      acc1 = _mm_add_ps(acc1, _mm_mul_ps(x0, b0));
      acc0 = _mm_add_ps(acc0, _mm_mul_ps(x1, a1));
      acc1 = _mm_add_ps(acc1, _mm_mul_ps(x1, b1));
      acc0 = _mm_add_ps(acc0, _mm_mul_ps(x2, a2));
      acc1 = _mm_add_ps(acc1, _mm_mul_ps(x2, b2));
      acc0 = _mm_add_ps(acc0, _mm_mul_ps(x3, a3));
      acc1 = _mm_add_ps(acc1, _mm_mul_ps(x3, b3));
    }
    for (; l < dim; ++l) {
      const __m128 xl = _mm_set1_ps(x[l]);
      acc0 = _mm_add_ps(acc0, _mm_mul_ps(xl, _mm_setr_ps(y[0][l], y[1][l], y[2][l], y[3][l])));
      acc1 = _mm_add_ps(acc1, _mm_mul_ps(xl, _mm_setr_ps(y[4][l], y[5][l], y[6][l], y[7][l])));
    }
    float dots[8];
    _mm_storeu_ps(dots, acc0);
    _mm_storeu_ps(dots + 4, acc1);
    for (int t = 0; t < 8; ++t) cands[i + t].dist = ReferenceL2(qn, db_norms[cands[i + t].id], dots[t]);
  }
#endif
  for (; i < cands.size(); ++i)
    cands[i].dist = ReferenceL2(qn, db_norms[cands[i].id], ReferenceDot(x, db + cands[i].id * dim, dim));
}

}  // namespace detail

float ReferenceDot(const float* x, const float* y, int dim) {
  float s = 0.0f;
  for (int l = 0; l < dim; ++l) s += x[l] * y[l];
  return s;
}

float ReferenceL2(float x_norm, float y_norm, float dot) {
  const float d = x_norm + y_norm - 2.0f * dot;
  return d < 0.0f ? 0.0f : d;
}

void FlatIndexOptions::Check() const {
  if (threads < 0) ThrowConfig("FlatIndexOptions.threads must be >= 0 (0 = all cores), got {}", threads);
  if (query_tile < 1) ThrowConfig("FlatIndexOptions.query_tile must be >= 1, got {}", query_tile);
  if (db_tile < 1) ThrowConfig("FlatIndexOptions.db_tile must be >= 1, got {}", db_tile);
  if (query_tile > kMaxBlockFloats / db_tile)
    ThrowConfig("FlatIndexOptions: query_tile x db_tile = {} x {} exceeds {} floats per worker", query_tile, db_tile,
                kMaxBlockFloats);
  if (max_active_queries < 1)
    ThrowConfig("FlatIndexOptions.max_active_queries must be >= 1, got {}", max_active_queries);
}

void SquaredNorms(const float* x, int64_t n, int dim, float* out) {
  for (int64_t i = 0; i < n; ++i) {
    const float* row = x + i * dim;
    double s = 0.0;
    for (int j = 0; j < dim; ++j) {
      const float p = row[j] * row[j];
      s += static_cast<double>(p);
    }
    out[i] = static_cast<float>(s);
  }
}

FlatL2Index::FlatL2Index(int dim, FlatIndexOptions options) : dim_(dim), options_(options) {
  detail::CheckDim(dim, "FlatL2Index");
  options_.Check();
}

void FlatL2Index::Add(const float* x, int64_t n) {
  detail::CheckCount(n, "database vectors", "FlatL2Index::Add");
  if (n == 0) return;
  if (x == nullptr) ThrowConfig("FlatL2Index::Add: null data for {} vectors", n);
  detail::CheckFinite(x, n, dim_, "database vector", "FlatL2Index::Add");
  data_.insert(data_.end(), x, x + n * dim_);
  norms_.resize(static_cast<size_t>(n_ + n));
  SquaredNorms(x, n, dim_, norms_.data() + n_);
  max_norm_ = std::max(max_norm_, *std::max_element(norms_.begin() + n_, norms_.end()));
  n_ += n;
}

size_t FlatL2Index::StorageBytes() const { return (data_.size() + norms_.size()) * sizeof(float); }

SearchResult FlatL2Index::Search(const float* q, int64_t nq, int k) const {
  detail::CheckK(k, "FlatL2Index::Search");
  detail::CheckCount(nq, "queries", "FlatL2Index::Search");
  SearchResult res = SearchResult::Padded(nq, k);
  if (nq == 0 || n_ == 0) return res;
  if (q == nullptr) ThrowConfig("FlatL2Index::Search: null data for {} queries", nq);
  detail::CheckFinite(q, nq, dim_, "query", "FlatL2Index::Search");

  std::vector<float> qnorms(static_cast<size_t>(nq));
  SquaredNorms(q, nq, dim_, qnorms.data());

  const int threads = ResolveThreads(options_.threads);
  const int64_t tq = options_.query_tile;
  const int64_t tdb = options_.db_tile;
  const int64_t n_dbt = CeilDiv(n_, tdb);
  // Bands alive at once: max_active_queries, fewer for a large k (about 256 MiB of bands), whole query tiles.
  const int64_t band_bytes = static_cast<int64_t>(sizeof(Neighbor)) * (2 * int64_t{k} + 32);
  const int64_t active = std::min(options_.max_active_queries, std::max<int64_t>(1, (int64_t{256} << 20) / band_bytes));
  const int64_t batch_rows = std::min(nq, CeilDiv(active, tq) * tq);

  TopKRows topk(batch_rows, k);
  std::vector<WorkerScratch> scratch(static_cast<size_t>(threads));
  // Blocks run on our workers; OpenBLAS must not start its own threads inside each product.
  ScopedBlasThreads single_threaded_blas(1);

  for (int64_t b0 = 0; b0 < nq; b0 += batch_rows) {
    const int64_t rows = std::min(batch_rows, nq - b0);
    const int64_t n_qt = CeilDiv(rows, tq);
    topk.Reset();
    for (int64_t r = 0; r < rows; ++r)
      topk.SetMargin(r, detail::ScreeningMargin(dim_, qnorms[static_cast<size_t>(b0 + r)], max_norm_));
    // Blocks of one query tile may run concurrently (different database tiles); their selection passes are
    // serialised per tile. Database-tile-major item order keeps concurrent workers on different query tiles.
    std::unique_ptr<std::mutex[]> locks(new std::mutex[static_cast<size_t>(n_qt)]);
    ParallelFor(static_cast<size_t>(n_dbt * n_qt), threads, [&](size_t item, int worker) {
      const int64_t dbt = static_cast<int64_t>(item) / n_qt;
      const int64_t qt = static_cast<int64_t>(item) % n_qt;
      const int64_t i0 = b0 + qt * tq;
      const int64_t m = std::min(tq, b0 + rows - i0);
      const int64_t j0 = dbt * tdb;
      const int64_t nb = std::min(tdb, n_ - j0);
      WorkerScratch& ws = scratch[static_cast<size_t>(worker)];
      std::vector<float>& buf = ws.ip;
      if (buf.size() < static_cast<size_t>(tq * tdb)) buf.resize(static_cast<size_t>(tq * tdb));
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(m), static_cast<int>(nb), dim_, 1.0f,
                  q + i0 * dim_, dim_, data_.data() + j0 * dim_, dim_, 0.0f, buf.data(), static_cast<int>(nb));
      std::lock_guard<std::mutex> lock(locks[static_cast<size_t>(qt)]);
      for (int64_t r = 0; r < m; ++r)
        detail::ScanRow(topk, i0 - b0 + r, qnorms[static_cast<size_t>(i0 + r)], norms_.data() + j0,
                        buf.data() + r * nb, nb, j0, ws.scan);
    });
    ParallelFor(static_cast<size_t>(n_qt), threads, [&](size_t qt, int) {
      const int64_t r0 = static_cast<int64_t>(qt) * tq;
      const int64_t r1 = std::min(rows, r0 + tq);
      for (int64_t r = r0; r < r1; ++r) {
        const int64_t i = b0 + r;
        const std::span<Neighbor> cands = topk.Candidates(r);
        detail::RecomputeReference(q + i * dim_, qnorms[static_cast<size_t>(i)], data_.data(), norms_.data(), dim_,
                                   cands);
        const size_t off = static_cast<size_t>(i * k);
        SelectTopK(cands, k, res.distances.data() + off, res.labels.data() + off);
      }
    });
  }
  return res;
}

}  // namespace vpr
