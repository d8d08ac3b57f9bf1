// Nearest-neighbour indexes over database descriptors (SPEC section 2 step 8): squared L2 distances, top-k per
// query. One small interface in the spirit of faiss::Index; implementations are chosen by a spec string:
//   "flat"                      exact, blocked BLAS products + partial top-k (search/flat_index.h)
//   "ivf-gemm:NLIST:NPROBE"     our inverted file: seeded L2 k-means lists, each list scanned against the block
//                               of queries probing it with one sgemm; flat's exact distances and tie order
//                               (approximate only in the lists probed; search/ivf_index.h)
//   "ivf-gemm:NLIST:recall=R"   the same, NPROBE chosen as the smallest giving mean recall@k >= R on a seeded
//                               sample of database vectors searched as queries
//   "flann-kdtree:TREES:CHECKS" FLANN randomized kd-trees (approximate), when FLANN is available
//   "flann-kmeans:BRANCHING:ITERATIONS:CHECKS"  FLANN hierarchical k-means tree (approximate, seeded)
//   "faiss-flat"                faiss::IndexFlatL2 (exact), when built with faiss
//   "ivf-flat:NLIST:NPROBE", "ivf-pq:NLIST:M:NBITS:NPROBE:RERANK", "hnsw:M:EFC:EFS"  faiss approximate and
//                               compressed indexes, seeded (search/faiss_index.h), when built with faiss
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace vpr {

// Row-major nq x k. Rows with fewer than k database vectors are padded with label -1 and distance +inf.
// Distances are squared L2; the exact indexes order equal distances by ascending database id.
struct SearchResult {
  int64_t nq = 0;
  int k = 0;
  std::vector<float> distances;
  std::vector<int64_t> labels;

  float distance(int64_t q, int j) const { return distances[static_cast<size_t>(q * k + j)]; }
  int64_t label(int64_t q, int j) const { return labels[static_cast<size_t>(q * k + j)]; }
  // A result of nq rows filled with the padding values.
  static SearchResult Padded(int64_t nq, int k);
};

class Index {
 public:
  virtual ~Index() = default;
  virtual int dim() const = 0;
  virtual int64_t size() const = 0;
  // Appends n database vectors (row-major n x dim). Ids continue from size().
  virtual void Add(const float* x, int64_t n) = 0;
  // Top-k of nq queries (row-major nq x dim); k >= 1 (ConfigError otherwise).
  virtual SearchResult Search(const float* q, int64_t nq, int k) const = 0;
  // Canonical spec string: MakeIndex(name(), dim()) builds an equivalent (empty) index.
  virtual std::string name() const = 0;
  // Bytes held for the database (vectors, norms, trees), for the storage columns of the reports.
  virtual size_t StorageBytes() const = 0;

  // Checked forms: `x` holds rows of `cols` floats; throws when cols != dim() or the size is not a multiple.
  void AddMatrix(std::span<const float> x, int64_t cols);
  SearchResult SearchMatrix(std::span<const float> q, int64_t cols, int k) const;
};

// Builds an empty index from a spec string (see the top of this file). threads = 0: ResolveThreads().
// Throws ConfigError naming the spec for unknown or malformed specs, and for kinds this build lacks.
std::unique_ptr<Index> MakeIndex(const std::string& spec, int dim, int threads = 0);

// The checks MakeIndex makes on a spec (ConfigError naming it), without keeping an index: at dimension `dim`, or
// with dim = 0 (not known yet, e.g. VLAD without PCA) only the dimension-free ones (not ivf-pq's "M divides d").
void CheckIndexSpec(const std::string& spec, int dim = 0);

// index.Search in chunks of `chunk` queries with a progress line per chunk (util/progress.h): the same results
// as one call for every index whose rows do not depend on query batches (all but faiss-flat, whose last bits
// may differ for a final chunk of fewer than 20 queries). chunk is a multiple of the faiss query tiles.
SearchResult SearchWithProgress(const Index& index, const float* q, int64_t nq, int k, int64_t chunk = 16384);

// Whether this build has the optional back-ends.
bool HaveFlann();
bool HaveFaiss();

namespace detail {
// Shared argument checks of Index implementations (messages name `who`).
void CheckDim(int dim, const char* who);
void CheckK(int k, const char* who);
void CheckCount(int64_t n, const char* what, const char* who);
// Every value finite (NaN/inf would make the ranking meaningless); names the row and column otherwise.
void CheckFinite(const float* x, int64_t n, int dim, const char* what, const char* who);
}  // namespace detail

}  // namespace vpr
