#include "search/ivf_index.h"

#include <cblas.h>

#include <algorithm>
#include <limits>
#include <mutex>
#include <random>

#include "search/screening.h"
#include "search/topk.h"
#include "util/blas.h"
#include "util/error.h"
#include "util/log.h"
#include "util/thread_pool.h"

namespace vpr {
namespace {

constexpr int kTrainRowsPerList = 64;  // k-means sample, as the faiss IVF wrappers (search/faiss_index.h)
constexpr int kKMeansIterations = 10;
constexpr int64_t kMaxBlockFloats = int64_t{1} << 28;

// min(n, cap) distinct rows of [0, n), drawn with a seeded partial Fisher-Yates shuffle, in draw order.
std::vector<int64_t> DrawRows(int64_t n, int64_t cap, uint64_t seed) {
  std::vector<int64_t> all(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
  const int64_t m = std::min(n, cap);
  std::mt19937_64 rng(seed);
  for (int64_t i = 0; i < m; ++i)
    std::swap(all[static_cast<size_t>(i)], all[static_cast<size_t>(i + static_cast<int64_t>(rng() % uint64_t(n - i)))]);
  all.resize(static_cast<size_t>(m));
  return all;
}

// Rows of each label in ascending row order: rows[start[l] .. start[l + 1]) have label l (counting sort).
struct Buckets {
  std::vector<int64_t> start, rows;
};

Buckets BucketByLabel(const int64_t* labels, int64_t n, int k) {
  Buckets b;
  b.start.assign(static_cast<size_t>(k) + 1, 0);
  for (int64_t i = 0; i < n; ++i) ++b.start[static_cast<size_t>(labels[i]) + 1];
  for (int l = 0; l < k; ++l) b.start[static_cast<size_t>(l) + 1] += b.start[static_cast<size_t>(l)];
  std::vector<int64_t> next(b.start.begin(), b.start.end() - 1);
  b.rows.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) b.rows[static_cast<size_t>(next[static_cast<size_t>(labels[i])]++)] = i;
  return b;
}

// One Lloyd update: each centre = mean of its rows (summed in double in row order); empty clusters take the
// rows farthest from their centres (largest distance, then lowest row), one each, in cluster order.
void UpdateCentres(const float* x, int dim, int k, const SearchResult& assigned, int threads, float* centres) {
  const int64_t n = assigned.nq;
  const Buckets b = BucketByLabel(assigned.labels.data(), n, k);
  ParallelFor(static_cast<size_t>(k), threads, [&](size_t l, int) {
    const int64_t r0 = b.start[l], r1 = b.start[l + 1];
    if (r0 == r1) return;
    std::vector<double> sum(static_cast<size_t>(dim), 0.0);
    for (int64_t r = r0; r < r1; ++r) {
      const float* row = x + b.rows[static_cast<size_t>(r)] * dim;
      for (int j = 0; j < dim; ++j) sum[static_cast<size_t>(j)] += row[j];
    }
    const double count = static_cast<double>(r1 - r0);
    for (int j = 0; j < dim; ++j) centres[l * dim + j] = static_cast<float>(sum[static_cast<size_t>(j)] / count);
  });
  std::vector<int> empty;
  for (int l = 0; l < k; ++l)
    if (b.start[static_cast<size_t>(l)] == b.start[static_cast<size_t>(l) + 1]) empty.push_back(l);
  if (empty.empty()) return;
  std::vector<int64_t> far(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) far[static_cast<size_t>(i)] = i;
  const auto farther = [&](int64_t a, int64_t c) {
    const float da = assigned.distances[static_cast<size_t>(a)], dc = assigned.distances[static_cast<size_t>(c)];
    return da > dc || (da == dc && a < c);
  };
  std::partial_sort(far.begin(), far.begin() + static_cast<std::ptrdiff_t>(empty.size()), far.end(), farther);
  for (size_t e = 0; e < empty.size(); ++e)
    std::copy_n(x + far[e] * dim, dim, centres + static_cast<int64_t>(empty[e]) * dim);
}

}  // namespace

std::vector<float> L2KMeans(const float* x, int64_t n, int dim, int k, int iterations, uint64_t seed, int threads) {
  if (k < 1 || n < k) ThrowInput("L2KMeans: {} rows cannot make {} clusters", n, k);
  std::vector<float> centres(static_cast<size_t>(k) * static_cast<size_t>(dim));
  const std::vector<int64_t> init = DrawRows(n, k, seed);
  for (int l = 0; l < k; ++l)
    std::copy_n(x + init[static_cast<size_t>(l)] * dim, dim, centres.data() + int64_t{l} * dim);
  FlatIndexOptions fo;
  fo.threads = threads;
  for (int it = 0; it < iterations; ++it) {
    // Exact nearest centres (ties: lowest centre), so the assignment does not depend on threads or blocks.
    FlatL2Index nearest(dim, fo);
    nearest.Add(centres.data(), k);
    const SearchResult assigned = nearest.Search(x, n, 1);
    UpdateCentres(x, dim, k, assigned, threads, centres.data());
  }
  return centres;
}

void IvfGemmOptions::Check() const {
  const std::string spec = Spec();
  if (nlist < 1) ThrowConfig("index spec '{}': NLIST must be >= 1, got {}", spec, nlist);
  if (!(recall >= 0 && recall <= 1))
    ThrowConfig("index spec ivf-gemm:{}:recall={}: recall must be in (0, 1] (0 = the fixed NPROBE), got {}", nlist,
                recall, recall);
  if (recall == 0 && nprobe < 1) ThrowConfig("index spec '{}': NPROBE must be >= 1, got {}", spec, nprobe);
  if (recall == 0 && nprobe > nlist) ThrowConfig("index spec '{}': NPROBE = {} exceeds NLIST = {}", spec, nprobe, nlist);
  if (tune_rows < 1) ThrowConfig("index spec '{}': tune_rows must be >= 1, got {}", spec, tune_rows);
  if (seed < 0) ThrowConfig("index spec '{}': seed must be >= 0, got {}", spec, seed);
  if (threads < 0) ThrowConfig("index spec '{}': threads must be >= 0 (0 = all cores), got {}", spec, threads);
  if (query_tile < 1) ThrowConfig("index spec '{}': query_tile must be >= 1, got {}", spec, query_tile);
  if (block_rows < 1 || block_cols < 1 || block_rows > kMaxBlockFloats / block_cols)
    ThrowConfig("index spec '{}': block_rows x block_cols = {} x {} must be >= 1 and at most {} floats", spec,
                block_rows, block_cols, kMaxBlockFloats);
}

std::string IvfGemmOptions::Spec() const {
  const std::string s = recall > 0 ? fmt::format("ivf-gemm:{}:recall={}", nlist, recall)
                                   : fmt::format("ivf-gemm:{}:{}", nlist, nprobe);
  return seed == 42 ? s : s + fmt::format(":seed={}", seed);
}

IvfGemmIndex::IvfGemmIndex(int dim, IvfGemmOptions options) : dim_(dim), options_(options) {
  detail::CheckDim(dim, "IvfGemmIndex");
  options_.Check();
}

IvfGemmIndex::~IvfGemmIndex() = default;

void IvfGemmIndex::SetNprobe(int nprobe) {
  IvfGemmOptions o = options_;
  o.nprobe = nprobe;
  o.recall = 0;
  o.Check();
  options_ = o;
}

std::vector<int64_t> IvfGemmIndex::ListSizes() const {
  std::vector<int64_t> sizes(static_cast<size_t>(options_.nlist), 0);
  for (size_t l = 0; l + 1 < offsets_.size(); ++l) sizes[l] = offsets_[l + 1] - offsets_[l];
  return sizes;
}

size_t IvfGemmIndex::StorageBytes() const {
  const size_t centroids = quantizer_ ? quantizer_->StorageBytes() : 0;
  return (vectors_.size() + norms_.size()) * sizeof(float) + ids_.size() * sizeof(int64_t) + centroids;
}

void IvfGemmIndex::Train(const float* x, int64_t n) {
  const IvfGemmOptions& o = options_;
  if (n < o.nlist) ThrowInput("index '{}': {} database vectors cannot train {} inverted lists", o.Spec(), n, o.nlist);
  std::vector<int64_t> rows = DrawRows(n, int64_t{kTrainRowsPerList} * o.nlist, static_cast<uint64_t>(o.seed));
  std::sort(rows.begin(), rows.end());
  std::vector<float> sample(rows.size() * static_cast<size_t>(dim_));
  for (size_t i = 0; i < rows.size(); ++i) std::copy_n(x + rows[i] * dim_, dim_, sample.data() + i * dim_);
  const int threads = ResolveThreads(o.threads);
  const std::vector<float> centres = L2KMeans(sample.data(), static_cast<int64_t>(rows.size()), dim_, o.nlist,
                                              kKMeansIterations, static_cast<uint64_t>(o.seed) + 1, threads);
  FlatIndexOptions fo;
  fo.threads = o.threads;
  quantizer_ = std::make_unique<FlatL2Index>(dim_, fo);
  quantizer_->Add(centres.data(), o.nlist);
  offsets_.assign(static_cast<size_t>(o.nlist) + 1, 0);
}

void IvfGemmIndex::Add(const float* x, int64_t n) {
  detail::CheckCount(n, "database vectors", "IvfGemmIndex::Add");
  if (n == 0) return;
  if (x == nullptr) ThrowConfig("IvfGemmIndex::Add: null data for {} vectors", n);
  detail::CheckFinite(x, n, dim_, "database vector", "IvfGemmIndex::Add");
  if (!quantizer_) Train(x, n);
  const int nlist = options_.nlist;
  const SearchResult assigned = quantizer_->Search(x, n, 1);
  const Buckets added = BucketByLabel(assigned.labels.data(), n, nlist);
  std::vector<float> norms(static_cast<size_t>(n));
  SquaredNorms(x, n, dim_, norms.data());
  // New layout: each list keeps its old slots, then its new vectors in ascending id order.
  std::vector<int64_t> offsets(static_cast<size_t>(nlist) + 1, 0);
  for (size_t l = 0; l < static_cast<size_t>(nlist); ++l)
    offsets[l + 1] = offsets[l] + (offsets_[l + 1] - offsets_[l]) + (added.start[l + 1] - added.start[l]);
  const size_t total = static_cast<size_t>(n_ + n), d = static_cast<size_t>(dim_);
  std::vector<float> vectors(total * d), slot_norms(total);
  std::vector<int64_t> ids(total);
  ParallelFor(static_cast<size_t>(nlist), ResolveThreads(options_.threads), [&](size_t l, int) {
    const int64_t old0 = offsets_[l], old1 = offsets_[l + 1];
    int64_t s = offsets[l];
    std::copy(vectors_.begin() + old0 * dim_, vectors_.begin() + old1 * dim_, vectors.begin() + s * dim_);
    std::copy(norms_.begin() + old0, norms_.begin() + old1, slot_norms.begin() + s);
    std::copy(ids_.begin() + old0, ids_.begin() + old1, ids.begin() + s);
    s += old1 - old0;
    for (int64_t r = added.start[l]; r < added.start[l + 1]; ++r, ++s) {
      const int64_t row = added.rows[static_cast<size_t>(r)];
      std::copy_n(x + row * dim_, dim_, vectors.begin() + s * dim_);
      slot_norms[static_cast<size_t>(s)] = norms[static_cast<size_t>(row)];
      ids[static_cast<size_t>(s)] = n_ + row;
    }
  });
  vectors_ = std::move(vectors);
  norms_ = std::move(slot_norms);
  ids_ = std::move(ids);
  offsets_ = std::move(offsets);
  max_norm_ = std::max(max_norm_, *std::max_element(norms.begin(), norms.end()));
  n_ += n;
  std::lock_guard<std::mutex> lock(tune_mu_);
  tuned_.clear();  // a tuned NPROBE belongs to the database it was measured on
}

SearchResult IvfGemmIndex::Search(const float* q, int64_t nq, int k) const {
  detail::CheckK(k, "IvfGemmIndex::Search");
  detail::CheckCount(nq, "queries", "IvfGemmIndex::Search");
  SearchResult res = SearchResult::Padded(nq, k);
  if (nq == 0 || n_ == 0) return res;
  if (q == nullptr) ThrowConfig("IvfGemmIndex::Search: null data for {} queries", nq);
  detail::CheckFinite(q, nq, dim_, "query", "IvfGemmIndex::Search");
  return SearchAll(q, nq, k, ProbeFor(k).nprobe);
}

SearchResult IvfGemmIndex::SearchAll(const float* q, int64_t nq, int k, int nprobe) const {
  SearchResult res = SearchResult::Padded(nq, k);
  for (int64_t t0 = 0; t0 < nq; t0 += options_.query_tile) {
    const int64_t m = std::min(options_.query_tile, nq - t0);
    SearchTile(q + t0 * dim_, m, k, nprobe, res.distances.data() + t0 * k, res.labels.data() + t0 * k);
  }
  return res;
}

IvfGemmIndex::Probe IvfGemmIndex::ProbeFor(int k) const {
  if (options_.recall == 0) return {options_.nprobe, 1.0, 0};
  if (n_ == 0) return {options_.nlist, 1.0, 0};  // nothing to measure: every (empty) list
  std::lock_guard<std::mutex> lock(tune_mu_);
  auto it = tuned_.find(k);
  if (it == tuned_.end()) it = tuned_.emplace(k, Tune(k)).first;
  return it->second;
}

namespace {

// Row q's first k labels of `res` (rows of k + 1) without `self` (or without the last when self is absent).
void LabelsWithout(const SearchResult& res, int64_t q, int64_t self, int k, int64_t* out) {
  int j = 0;
  for (int i = 0; i <= k && j < k; ++i)
    if (const int64_t l = res.label(q, i); l != self) out[j++] = l;
}

// Fraction of the rows' exact top-k found in their approximate top-k (both without the row itself). Padding
// (label -1, when the database holds fewer than k + 1 vectors) is neither a neighbour to find nor a hit.
double SampleRecallOf(const SearchResult& approx, const SearchResult& exact, const std::vector<int64_t>& self, int k) {
  std::vector<int64_t> a(static_cast<size_t>(k)), e(static_cast<size_t>(k));
  double hit = 0, wanted = 0;
  for (int64_t q = 0; q < exact.nq; ++q) {
    LabelsWithout(exact, q, self[static_cast<size_t>(q)], k, e.data());
    LabelsWithout(approx, q, self[static_cast<size_t>(q)], k, a.data());
    std::sort(e.begin(), e.end());
    wanted += static_cast<double>(e.end() - std::upper_bound(e.begin(), e.end(), int64_t{-1}));
    for (int64_t l : a) hit += l >= 0 && std::binary_search(e.begin(), e.end(), l);
  }
  return wanted > 0 ? hit / wanted : 1.0;
}

}  // namespace

std::vector<int64_t> IvfGemmIndex::SampleSlots() const {
  std::vector<int64_t> slots = DrawRows(n_, options_.tune_rows, static_cast<uint64_t>(options_.seed) + 2);
  std::sort(slots.begin(), slots.end());
  return slots;
}

std::vector<int64_t> IvfGemmIndex::TuningSample() const {
  std::vector<int64_t> ids = SampleSlots();
  for (int64_t& s : ids) s = ids_[static_cast<size_t>(s)];
  return ids;
}

IvfGemmIndex::TuneSample IvfGemmIndex::MakeTuneSample(int k) const {
  TuneSample t;
  const std::vector<int64_t> slots = SampleSlots();
  const int64_t m = static_cast<int64_t>(slots.size());
  t.q.resize(static_cast<size_t>(m * dim_));
  t.self.resize(static_cast<size_t>(m));
  for (int64_t i = 0; i < m; ++i) {
    const int64_t s = slots[static_cast<size_t>(i)];
    std::copy_n(vectors_.data() + s * dim_, dim_, t.q.data() + i * dim_);
    t.self[static_cast<size_t>(i)] = ids_[static_cast<size_t>(s)];
  }
  t.exact = SearchAll(t.q.data(), m, k + 1, options_.nlist);
  return t;
}

double IvfGemmIndex::RecallOn(const TuneSample& t, int k, int nprobe) const {
  if (nprobe == options_.nlist) return 1.0;
  const SearchResult approx = SearchAll(t.q.data(), t.exact.nq, k + 1, nprobe);
  return SampleRecallOf(approx, t.exact, t.self, k);
}

double IvfGemmIndex::SampleRecall(int k, int nprobe) const {
  detail::CheckK(k, "IvfGemmIndex::SampleRecall");
  if (nprobe < 1 || nprobe > options_.nlist)
    ThrowConfig("index '{}': NPROBE {} is not in 1..{}", options_.Spec(), nprobe, options_.nlist);
  if (n_ == 0) return 1.0;
  return RecallOn(MakeTuneSample(k), k, nprobe);
}

// The smallest NPROBE whose sample recall@k reaches options_.recall (file comment): doubling from 1, then
// bisecting between the last one short of it and the first one reaching it.
IvfGemmIndex::Probe IvfGemmIndex::Tune(int k) const {
  const int nlist = options_.nlist;
  const TuneSample t = MakeTuneSample(k);
  int lo = 0, hi = 1;  // recall(lo) < target (lo = 0: none tried yet), recall(hi) >= target once found
  double r_hi = RecallOn(t, k, hi);
  while (r_hi < options_.recall && hi < nlist) {
    lo = hi;
    hi = std::min(nlist, 2 * hi);
    r_hi = RecallOn(t, k, hi);
  }
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    const double r = RecallOn(t, k, mid);
    if (r >= options_.recall) {
      hi = mid;
      r_hi = r;
    } else {
      lo = mid;
    }
  }
  LogInfo("index {}: NPROBE {} of {} lists gives recall@{} {:.4f} on {} database vectors searched as queries",
          options_.Spec(), hi, nlist, k, r_hi, t.exact.nq);
  return {hi, r_hi, t.exact.nq};
}

namespace {

// Queries [r0, r1) of a list's probe rows, multiplied against the list in one product per block_cols entries.
struct ListBlock {
  int list;
  int64_t r0, r1;
  int64_t cost;  // entries x queries (schedules big blocks first; never changes results)
};

struct BlockScratch {
  std::vector<float> queries, ip;
  detail::ScanScratch scan;
};

// ScanRow, but a row's first candidates set its bound from a prefix of max(2k, 64) of them: the first list of
// a row is often one of the longest (blocks run longest first), and a selection over all of it (ScanRow's
// first block) costs about as much as its product. The rest goes through ScanRow's vector bound test.
void ScanListRow(TopKRows& topk, int64_t row, float qnorm, const float* norms, const float* ip, int64_t nb,
                 int64_t id0, detail::ScanScratch& scratch) {
  if (topk.bound(row) == std::numeric_limits<float>::infinity()) {
    const int64_t prefix = std::min<int64_t>(nb, std::max(2 * topk.k(), 64));
    detail::ScanRow(topk, row, qnorm, norms, ip, prefix, id0, scratch);
    norms += prefix;
    ip += prefix;
    id0 += prefix;
    nb -= prefix;
  }
  if (nb > 0) detail::ScanRow(topk, row, qnorm, norms, ip, nb, id0, scratch);
}

}  // namespace

void IvfGemmIndex::SearchTile(const float* q, int64_t m, int k, int probes_per_query, float* dist, int64_t* labels) const {
  const int threads = ResolveThreads(options_.threads);
  std::vector<float> qnorms(static_cast<size_t>(m));
  SquaredNorms(q, m, dim_, qnorms.data());
  const SearchResult probes = quantizer_->Search(q, m, probes_per_query);
  // probe.rows[probe.start[l] ..): the queries (rows of this tile) probing list l, ascending.
  const Buckets probe = BucketByLabel(probes.labels.data(), static_cast<int64_t>(probes.labels.size()), options_.nlist);
  std::vector<ListBlock> blocks;
  int64_t scanned = 0;
  for (int l = 0; l < options_.nlist; ++l) {
    const int64_t entries = offsets_[static_cast<size_t>(l) + 1] - offsets_[static_cast<size_t>(l)];
    const int64_t p0 = probe.start[static_cast<size_t>(l)], p1 = probe.start[static_cast<size_t>(l) + 1];
    if (entries == 0) continue;
    scanned += entries * (p1 - p0);
    for (int64_t r = p0; r < p1; r += options_.block_rows) {
      const int64_t r1 = std::min(p1, r + options_.block_rows);
      blocks.push_back({l, r, r1, entries * (r1 - r)});
    }
  }
  std::stable_sort(blocks.begin(), blocks.end(),
                   [](const ListBlock& a, const ListBlock& b) { return a.cost > b.cost; });
  // probe.rows holds (query row * nprobe + j): the query is that / nprobe.
  const int64_t nprobe = probes_per_query;

  TopKRows topk(m, k);
  for (int64_t r = 0; r < m; ++r)
    topk.SetMargin(r, detail::ScreeningMargin(dim_, qnorms[static_cast<size_t>(r)], max_norm_));
  std::unique_ptr<std::mutex[]> locks(new std::mutex[static_cast<size_t>(m)]);
  std::vector<BlockScratch> scratch(static_cast<size_t>(threads));
  ScopedBlasThreads single_threaded_blas(1);  // blocks run on our workers
  ParallelFor(blocks.size(), threads, [&](size_t i, int worker) {
    const ListBlock& b = blocks[i];
    const int64_t rows = b.r1 - b.r0;
    BlockScratch& ws = scratch[static_cast<size_t>(worker)];
    ws.queries.resize(static_cast<size_t>(rows * dim_));
    ws.ip.resize(static_cast<size_t>(rows * options_.block_cols));
    for (int64_t j = 0; j < rows; ++j)
      std::copy_n(q + probe.rows[static_cast<size_t>(b.r0 + j)] / nprobe * dim_, dim_, ws.queries.data() + j * dim_);
    const int64_t e0 = offsets_[static_cast<size_t>(b.list)], e1 = offsets_[static_cast<size_t>(b.list) + 1];
    for (int64_t c0 = e0; c0 < e1; c0 += options_.block_cols) {
      const int64_t nb = std::min(options_.block_cols, e1 - c0);
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(rows), static_cast<int>(nb), dim_, 1.0f,
                  ws.queries.data(), dim_, vectors_.data() + c0 * dim_, dim_, 0.0f, ws.ip.data(), static_cast<int>(nb));
      for (int64_t j = 0; j < rows; ++j) {
        const int64_t row = probe.rows[static_cast<size_t>(b.r0 + j)] / nprobe;
        std::lock_guard<std::mutex> lock(locks[static_cast<size_t>(row)]);
        ScanListRow(topk, row, qnorms[static_cast<size_t>(row)], norms_.data() + c0, ws.ip.data() + j * nb, nb, c0,
                    ws.scan);
      }
    }
  });
  scanned_ += scanned;
  // Survivors get the exact distances (slots index vectors_), then their database ids, then the top-k.
  const int64_t chunk = 256;
  ParallelFor(static_cast<size_t>((m + chunk - 1) / chunk), threads, [&](size_t c, int) {
    for (int64_t r = static_cast<int64_t>(c) * chunk; r < std::min(m, static_cast<int64_t>(c + 1) * chunk); ++r) {
      const std::span<Neighbor> cands = topk.Candidates(r);
      detail::RecomputeReference(q + r * dim_, qnorms[static_cast<size_t>(r)], vectors_.data(), norms_.data(), dim_,
                                 cands);
      for (Neighbor& nb : cands) nb.id = ids_[static_cast<size_t>(nb.id)];
      SelectTopK(cands, k, dist + r * k, labels + r * k);
    }
  });
}

}  // namespace vpr
