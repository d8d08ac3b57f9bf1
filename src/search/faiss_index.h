// faiss::IndexFlatL2 behind our Index interface (built only when VPRBENCH_HAVE_FAISS): the reference code's
// index, kept to check FlatL2Index against and to benchmark it (bench/search_bench.cc).
// faiss computes the products with OpenBLAS' own threads and selects with OpenMP threads; Search sets both to
// the index's thread count and restores them afterwards.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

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
