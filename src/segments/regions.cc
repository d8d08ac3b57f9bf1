#include "segments/regions.h"

#include <bit>

#include "util/error.h"

namespace vpr {

RegionSet::RegionSet(int rows, int cols)
    : rows_(rows), cols_(cols), words_((cols + 63) / 64), bits_(static_cast<size_t>(rows) * ((cols + 63) / 64), 0) {}

int64_t RegionSet::RowCount(int r) const {
  int64_t n = 0;
  const uint64_t* row = Row(r);
  for (int k = 0; k < words_; ++k) n += std::popcount(row[k]);
  return n;
}

BoolMatrix BoolMatrix::Identity(int size) {
  BoolMatrix m(size);
  for (int i = 0; i < size; ++i) m.at(i, i) = 1;
  return m;
}

RegionSet ExpandRegions(const BoolMatrix& B, const RegionSet& base) {
  VPR_CHECK(B.n == base.rows(), "adjacency is {}x{} but there are {} segments", B.n, B.n, base.rows());
  RegionSet out(base.rows(), base.cols());
  const int words = base.words_per_row();
  for (int s = 0; s < B.n; ++s) {
    uint64_t* dst = out.Row(s);
    for (int u = 0; u < B.n; ++u) {
      if (!B.at(s, u)) continue;
      const uint64_t* src = base.Row(u);
      for (int k = 0; k < words; ++k) dst[k] |= src[k];
    }
  }
  return out;
}

BoolMatrix MatrixPowerBool(const BoolMatrix& A, int order) {
  VPR_CHECK(order >= 0, "order must be >= 0, got {}", order);
  if (order == 0) return BoolMatrix::Identity(A.n);
  // P = A; repeat P = binarise(P A). Binarising after each product gives the same nonzero pattern as the
  // reference's float products followed by .bool() (all entries are non-negative, so no cancellation).
  BoolMatrix P = A;
  for (int step = 1; step < order; ++step) {
    BoolMatrix Q(A.n);
    for (int i = 0; i < A.n; ++i)
      for (int k = 0; k < A.n; ++k) {
        if (!P.at(i, k)) continue;
        for (int j = 0; j < A.n; ++j) Q.at(i, j) |= A.at(k, j);
      }
    P = std::move(Q);
  }
  return P;
}

}  // namespace vpr
