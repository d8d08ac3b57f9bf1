#include "search/flann_index.h"

#include <flann/flann.h>

#include <algorithm>
#include <climits>
#include <limits>
#include <mutex>

#include "search/topk.h"
#include "util/error.h"
#include "util/thread_pool.h"

namespace vpr {
namespace {

constexpr long kDefaultSeed = 42;

// FLANN seeds and draws from the process-wide C rand() stream and keeps its distance type in a global: builds
// are serialised so that concurrent builds cannot interleave draws.
std::mutex& FlannBuildMutex() {
  static std::mutex m;
  return m;
}

FLANNParameters MakeParams(const FlannOptions& o) {
  FLANNParameters p = DEFAULT_FLANN_PARAMETERS;
  p.algorithm = o.algorithm == FlannOptions::Algorithm::kKdTree ? FLANN_INDEX_KDTREE : FLANN_INDEX_KMEANS;
  p.checks = o.checks;
  p.eps = 0.0f;
  p.sorted = 1;
  p.cores = ResolveThreads(o.threads);
  p.trees = o.trees;
  p.branching = o.branching;
  p.iterations = o.iterations;
  p.centers_init = FLANN_CENTERS_KMEANSPP;  // draws from rand(); FLANN_CENTERS_RANDOM uses std::random_device
  p.cb_index = 0.2f;
  p.target_precision = -1.0f;  // no autotuning
  p.log_level = FLANN_LOG_NONE;
  p.random_seed = o.seed;
  return p;
}

}  // namespace

void FlannOptions::Check() const {
  if (trees < 1) ThrowConfig("FlannOptions.trees must be >= 1, got {}", trees);
  if (branching < 2) ThrowConfig("FlannOptions.branching must be >= 2, got {}", branching);
  if (iterations < 1) ThrowConfig("FlannOptions.iterations must be >= 1, got {}", iterations);
  if (checks < 1) ThrowConfig("FlannOptions.checks must be >= 1, got {}", checks);
  if (threads < 0) ThrowConfig("FlannOptions.threads must be >= 0 (0 = all cores), got {}", threads);
  if (seed < 1) ThrowConfig("FlannOptions.seed must be >= 1, got {}", seed);
}

std::string FlannOptions::Spec() const {
  std::string s = algorithm == Algorithm::kKdTree ? fmt::format("flann-kdtree:{}:{}", trees, checks)
                                                  : fmt::format("flann-kmeans:{}:{}:{}", branching, iterations, checks);
  if (seed != kDefaultSeed) s += fmt::format(":seed={}", seed);
  return s;
}

FlannIndex::FlannIndex(int dim, FlannOptions options) : dim_(dim), options_(options) {
  detail::CheckDim(dim, "FlannIndex");
  options_.Check();
}

FlannIndex::~FlannIndex() { Free(); }

void FlannIndex::Free() {
  if (index_ == nullptr) return;
  FLANNParameters p = MakeParams(options_);
  flann_free_index_float(index_, &p);
  index_ = nullptr;
}

void FlannIndex::Add(const float* x, int64_t n) {
  detail::CheckCount(n, "database vectors", "FlannIndex::Add");
  if (n == 0) return;
  if (x == nullptr) ThrowConfig("FlannIndex::Add: null data for {} vectors", n);
  if (n_ + n > INT_MAX) ThrowConfig("FlannIndex::Add: FLANN ids are 32-bit, {} vectors exceed {}", n_ + n, INT_MAX);
  detail::CheckFinite(x, n, dim_, "database vector", "FlannIndex::Add");
  Free();
  data_.insert(data_.end(), x, x + n * dim_);
  n_ += n;
  FLANNParameters p = MakeParams(options_);
  float speedup = 0.0f;
  std::lock_guard<std::mutex> lock(FlannBuildMutex());
  flann_set_distance_type(FLANN_DIST_EUCLIDEAN, 0);
  index_ = flann_build_index_float(data_.data(), static_cast<int>(n_), dim_, &speedup, &p);
  if (index_ == nullptr) Throw("FlannIndex::Add: FLANN failed to build '{}' over {} x {} points", name(), n_, dim_);
}

SearchResult FlannIndex::Search(const float* q, int64_t nq, int k) const {
  detail::CheckK(k, "FlannIndex::Search");
  detail::CheckCount(nq, "queries", "FlannIndex::Search");
  SearchResult res = SearchResult::Padded(nq, k);
  if (nq == 0 || n_ == 0) return res;
  if (q == nullptr) ThrowConfig("FlannIndex::Search: null data for {} queries", nq);
  if (nq > INT_MAX) ThrowConfig("FlannIndex::Search: {} queries exceed FLANN's 32-bit count", nq);
  detail::CheckFinite(q, nq, dim_, "query", "FlannIndex::Search");
  const int kk = static_cast<int>(std::min<int64_t>(k, n_));
  std::vector<int> idx(static_cast<size_t>(nq * kk), -1);
  std::vector<float> dst(static_cast<size_t>(nq * kk), std::numeric_limits<float>::infinity());
  FLANNParameters p = MakeParams(options_);
  // The C API takes non-const pointers but does not write the queries.
  const int rc = flann_find_nearest_neighbors_index_float(index_, const_cast<float*>(q), static_cast<int>(nq),
                                                          idx.data(), dst.data(), kk, &p);
  if (rc < 0) Throw("FlannIndex::Search: FLANN search failed ('{}', {} queries, k = {})", name(), nq, kk);
  std::vector<Neighbor> row(static_cast<size_t>(kk));
  for (int64_t i = 0; i < nq; ++i) {
    int m = 0;
    for (int j = 0; j < kk; ++j) {
      const size_t s = static_cast<size_t>(i * kk + j);
      if (idx[s] >= 0 && idx[s] < n_) row[static_cast<size_t>(m++)] = Neighbor{dst[s], idx[s]};
    }
    std::sort(row.begin(), row.begin() + m, NeighborLess);
    for (int j = 0; j < m; ++j) {
      res.distances[static_cast<size_t>(i * k + j)] = row[static_cast<size_t>(j)].dist;
      res.labels[static_cast<size_t>(i * k + j)] = row[static_cast<size_t>(j)].id;
    }
  }
  return res;
}

size_t FlannIndex::StorageBytes() const {
  size_t bytes = data_.size() * sizeof(float);
  if (index_ != nullptr) {
    const int used = flann_used_memory_float(index_);
    if (used > 0) bytes += static_cast<size_t>(used);
  }
  return bytes;
}

}  // namespace vpr
