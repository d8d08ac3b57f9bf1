#include "search/index.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "search/flat_index.h"
#include "search/flann_index.h"
#include "search/ivf_index.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/strings.h"

#if VPRBENCH_HAVE_FAISS
#include "search/faiss_index.h"
#endif

namespace vpr {

SearchResult SearchResult::Padded(int64_t nq, int k) {
  SearchResult r;
  r.nq = nq;
  r.k = k;
  r.distances.assign(static_cast<size_t>(nq * k), std::numeric_limits<float>::infinity());
  r.labels.assign(static_cast<size_t>(nq * k), -1);
  return r;
}

namespace detail {

void CheckDim(int dim, const char* who) {
  if (dim < 1) ThrowConfig("{}: dimension must be >= 1, got {}", who, dim);
}

void CheckK(int k, const char* who) {
  if (k < 1) ThrowConfig("{}: k must be >= 1, got {}", who, k);
}

void CheckCount(int64_t n, const char* what, const char* who) {
  if (n < 0) ThrowConfig("{}: number of {} must be >= 0, got {}", who, what, n);
}

void CheckFinite(const float* x, int64_t n, int dim, const char* what, const char* who) {
  const int64_t total = n * dim;
  for (int64_t i = 0; i < total; ++i)
    if (!std::isfinite(x[i]))
      ThrowInput("{}: {} {} has a non-finite value {} at column {}", who, what, i / dim, x[i], i % dim);
}

}  // namespace detail

void Index::AddMatrix(std::span<const float> x, int64_t cols) {
  if (cols != dim())
    ThrowConfig("{}: database vectors have {} columns, the index dimension is {}", name(), cols, dim());
  if (x.size() % static_cast<size_t>(dim()) != 0)
    ThrowConfig("{}: {} database values are not a whole number of rows of {}", name(), x.size(), dim());
  Add(x.data(), static_cast<int64_t>(x.size() / static_cast<size_t>(dim())));
}

SearchResult Index::SearchMatrix(std::span<const float> q, int64_t cols, int k) const {
  if (cols != dim()) ThrowConfig("{}: queries have {} columns, the index dimension is {}", name(), cols, dim());
  if (q.size() % static_cast<size_t>(dim()) != 0)
    ThrowConfig("{}: {} query values are not a whole number of rows of {}", name(), q.size(), dim());
  return Search(q.data(), static_cast<int64_t>(q.size() / static_cast<size_t>(dim())), k);
}

SearchResult SearchWithProgress(const Index& index, const float* q, int64_t nq, int k, int64_t chunk) {
  if (chunk < 1) ThrowConfig("SearchWithProgress: chunk must be >= 1, got {}", chunk);
  if (nq <= chunk) {
    Progress progress(fmt::format("search {}", index.name()), 1);  // a heartbeat line in logs
    return index.Search(q, nq, k);
  }
  SearchResult all = SearchResult::Padded(nq, k);
  Progress progress(fmt::format("search {} (queries)", index.name()), static_cast<size_t>(nq));
  for (int64_t b = 0; b < nq; b += chunk) {
    const int64_t n = std::min(chunk, nq - b);
    const SearchResult r = index.Search(q + b * index.dim(), n, k);
    std::copy(r.distances.begin(), r.distances.end(), all.distances.begin() + b * k);
    std::copy(r.labels.begin(), r.labels.end(), all.labels.begin() + b * k);
    progress.Tick(static_cast<size_t>(n));
  }
  return all;
}

bool HaveFlann() {
#if VPRBENCH_HAVE_FLANN
  return true;
#else
  return false;
#endif
}

bool HaveFaiss() {
#if VPRBENCH_HAVE_FAISS
  return true;
#else
  return false;
#endif
}

namespace {

constexpr const char* kKnownSpecs =
    "flat, ivf-gemm:NLIST:NPROBE, ivf-gemm:NLIST:recall=R, flann-kdtree:TREES:CHECKS, flann-kmeans:BRANCHING:ITERATIONS:CHECKS, faiss-flat, "
    "ivf-flat:NLIST:NPROBE, ivf-pq:NLIST:M:NBITS:NPROBE:RERANK, hnsw:M:EFC:EFS (optional :seed=N after the "
    "ivf-gemm, FLANN, IVF and HNSW specs)";

int SpecInt(const std::string& spec, const std::string& field, const std::string& text) {
  int v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || v < 1)
    ThrowConfig("index spec '{}': {} must be a positive integer, got '{}'", spec, field, text);
  return v;
}

// A number in (0, 1], e.g. ivf-gemm's recall=R.
double SpecFraction(const std::string& spec, const std::string& field, const std::string& text) {
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !(v > 0 && v <= 1))
    ThrowConfig("index spec '{}': {} must be a number in (0, 1], got '{}'", spec, field, text);
  return v;
}

#if VPRBENCH_HAVE_FAISS
int SpecCount(const std::string& spec, const std::string& field, const std::string& text) {
  if (text == "0") return 0;
  return SpecInt(spec, field, text);
}
#endif

// "seed=N" as an optional last field of the approximate specs.
bool TakeSeed(const std::string& spec, std::vector<std::string>& parts, long* seed) {
  if (parts.empty() || !StartsWith(parts.back(), "seed=")) return false;
  *seed = SpecInt(spec, "seed", parts.back().substr(5));
  parts.pop_back();
  return true;
}

}  // namespace

std::unique_ptr<Index> MakeIndex(const std::string& spec, int dim, int threads) {
  detail::CheckDim(dim, "MakeIndex");
  if (threads < 0) ThrowConfig("MakeIndex('{}'): threads must be >= 0 (0 = all cores), got {}", spec, threads);
  std::vector<std::string> parts = Split(spec, ':');
  const std::string kind = parts.empty() ? std::string() : parts[0];
  if (kind == "flat" && parts.size() == 1) {
    FlatIndexOptions o;
    o.threads = threads;
    return std::make_unique<FlatL2Index>(dim, o);
  }
  if (kind == "ivf-gemm") {
    IvfGemmOptions o;
    o.threads = threads;
    TakeSeed(spec, parts, &o.seed);
    if (parts.size() != 3)
      ThrowConfig("index spec '{}': expected ivf-gemm:NLIST:NPROBE[:seed=N] or ivf-gemm:NLIST:recall=R[:seed=N]", spec);
    o.nlist = SpecInt(spec, "NLIST", parts[1]);
    if (StartsWith(parts[2], "recall=")) {
      o.recall = SpecFraction(spec, "recall", parts[2].substr(7));
    } else {
      o.nprobe = SpecInt(spec, "NPROBE", parts[2]);
    }
    return std::make_unique<IvfGemmIndex>(dim, o);  // its options' Check() refuses NPROBE > NLIST
  }
  if (kind == "flann-kdtree" || kind == "flann-kmeans") {
    FlannOptions o;
    o.threads = threads;
    TakeSeed(spec, parts, &o.seed);
    if (kind == "flann-kdtree") {
      if (parts.size() != 3) ThrowConfig("index spec '{}': expected flann-kdtree:TREES:CHECKS", spec);
      o.algorithm = FlannOptions::Algorithm::kKdTree;
      o.trees = SpecInt(spec, "TREES", parts[1]);
      o.checks = SpecInt(spec, "CHECKS", parts[2]);
    } else {
      if (parts.size() != 4) ThrowConfig("index spec '{}': expected flann-kmeans:BRANCHING:ITERATIONS:CHECKS", spec);
      o.algorithm = FlannOptions::Algorithm::kKMeans;
      o.branching = SpecInt(spec, "BRANCHING", parts[1]);
      o.iterations = SpecInt(spec, "ITERATIONS", parts[2]);
      o.checks = SpecInt(spec, "CHECKS", parts[3]);
    }
#if VPRBENCH_HAVE_FLANN
    return std::make_unique<FlannIndex>(dim, o);
#else
    ThrowConfig("index spec '{}': this build has no FLANN (libflann-dev not found)", spec);
#endif
  }
  if (kind == "ivf-flat" || kind == "ivf-pq" || kind == "hnsw") {
#if VPRBENCH_HAVE_FAISS
    FaissApproxOptions o;
    o.threads = threads;
    TakeSeed(spec, parts, &o.seed);
    if (kind == "ivf-flat") {
      if (parts.size() != 3) ThrowConfig("index spec '{}': expected ivf-flat:NLIST:NPROBE", spec);
      o.nlist = SpecInt(spec, "NLIST", parts[1]);
      o.nprobe = SpecInt(spec, "NPROBE", parts[2]);
    } else if (kind == "ivf-pq") {
      if (parts.size() != 6) ThrowConfig("index spec '{}': expected ivf-pq:NLIST:M:NBITS:NPROBE:RERANK", spec);
      o.kind = FaissApproxOptions::Kind::kIvfPq;
      o.nlist = SpecInt(spec, "NLIST", parts[1]);
      o.m = SpecInt(spec, "M", parts[2]);
      o.nbits = SpecInt(spec, "NBITS", parts[3]);
      o.nprobe = SpecInt(spec, "NPROBE", parts[4]);
      o.rerank = SpecCount(spec, "RERANK", parts[5]);
    } else {
      if (parts.size() != 4) ThrowConfig("index spec '{}': expected hnsw:M:EFC:EFS", spec);
      o.kind = FaissApproxOptions::Kind::kHnsw;
      o.hnsw_m = SpecInt(spec, "M", parts[1]);
      o.ef_construction = SpecInt(spec, "EFC", parts[2]);
      o.ef_search = SpecInt(spec, "EFS", parts[3]);
    }
    return std::make_unique<FaissApproxIndex>(dim, o);
#else
    ThrowConfig("index spec '{}': this build has no faiss (configure with libfaiss-dev installed)", spec);
#endif
  }
  if (kind == "faiss-flat" && parts.size() == 1) {
#if VPRBENCH_HAVE_FAISS
    return std::make_unique<FaissFlatIndex>(dim, threads);
#else
    ThrowConfig("index spec '{}': this build has no faiss (configure with libfaiss-dev installed)", spec);
#endif
  }
  ThrowConfig("unknown index spec '{}' (known: {})", spec, kKnownSpecs);
}

void CheckIndexSpec(const std::string& spec, int dim) {
  if (dim > 0) {
    (void)MakeIndex(spec, dim, 1);
    return;
  }
  // Every field but ivf-pq's M is independent of the dimension, and M divides d = M.
  const std::vector<std::string> parts = Split(spec, ':');
  const bool pq = parts.size() > 2 && parts[0] == "ivf-pq";
  (void)MakeIndex(spec, pq ? SpecInt(spec, "M", parts[2]) : 8, 1);
}

}  // namespace vpr
