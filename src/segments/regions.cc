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

namespace {

// The rows of a square boolean matrix as bit sets.
RegionSet BitRows(const BoolMatrix& A) {
  RegionSet bits(A.n, A.n);
  for (int i = 0; i < A.n; ++i)
    for (int j = 0; j < A.n; ++j)
      if (A.at(i, j)) bits.Set(i, j);
  return bits;
}

BoolMatrix FromBitRows(const RegionSet& bits) {
  BoolMatrix A(bits.rows());
  for (int i = 0; i < A.n; ++i)
    for (int j = 0; j < A.n; ++j) A.at(i, j) = bits.Get(i, j);
  return A;
}

// binarise(P A) on bit rows (P: r x n, A: n x m): row i is the OR of the rows k of A with P[i, k] = 1, a word
// at a time.
RegionSet BoolProduct(const RegionSet& P, const RegionSet& A) {
  RegionSet Q(P.rows(), A.cols());
  const int p_words = P.words_per_row(), a_words = A.words_per_row();
  for (int i = 0; i < P.rows(); ++i) {
    uint64_t* dst = Q.Row(i);
    for (int w = 0; w < p_words; ++w)
      for (uint64_t bits = P.Row(i)[w]; bits != 0; bits &= bits - 1) {
        const uint64_t* src = A.Row(w * 64 + std::countr_zero(bits));
        for (int k = 0; k < a_words; ++k) dst[k] |= src[k];
      }
  }
  return Q;
}

}  // namespace

RegionSet ExpandRegions(const BoolMatrix& B, const RegionSet& base) {
  VPR_CHECK(B.n == base.rows(), "adjacency is {}x{} but there are {} segments", B.n, B.n, base.rows());
  return BoolProduct(BitRows(B), base);
}

BoolMatrix MatrixPowerBool(const BoolMatrix& A, int order) {
  VPR_CHECK(order >= 0, "order must be >= 0, got {}", order);
  if (order == 0) return BoolMatrix::Identity(A.n);
  // P = A; repeat P = binarise(P A). Binarising after each product gives the same nonzero pattern as the
  // reference's float products followed by .bool() (all entries are non-negative, so no cancellation).
  const RegionSet a = BitRows(A);
  RegionSet P = a;
  for (int step = 1; step < order; ++step) P = BoolProduct(P, a);
  return FromBitRows(P);
}

}  // namespace vpr
