// Segments and SuperSegments on the feature grid (paper section 3.2, SPEC section 2 steps 1-5).
// A RegionSet is a binary S x N matrix (S regions, N = h*w patches) stored as packed bit rows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vpr {

class RegionSet {
 public:
  RegionSet() = default;
  RegionSet(int rows, int cols);
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  bool Get(int r, int c) const { return (bits_[Word(r, c)] >> (c & 63)) & 1u; }
  void Set(int r, int c) { bits_[Word(r, c)] |= uint64_t{1} << (c & 63); }
  const uint64_t* Row(int r) const { return bits_.data() + static_cast<size_t>(r) * words_; }
  uint64_t* Row(int r) { return bits_.data() + static_cast<size_t>(r) * words_; }
  int words_per_row() const { return words_; }
  int64_t RowCount(int r) const;  // number of patches in region r
  bool operator==(const RegionSet& o) const = default;

 private:
  size_t Word(int r, int c) const { return static_cast<size_t>(r) * words_ + (c >> 6); }
  int rows_ = 0, cols_ = 0, words_ = 0;
  std::vector<uint64_t> bits_;
};

// Whether any of n mask bytes is nonzero: a branch-free OR the compiler vectorises, so that the mask passes
// (grid pooling, centroids) can skip a SAM row that is empty (most rows of most masks) for ~1/16 of its cost.
inline bool AnyNonzero(const uint8_t* bytes, int n) {
  uint8_t any = 0;
  for (int i = 0; i < n; ++i) any |= bytes[i];
  return any != 0;
}

// Square boolean matrix (segment adjacency). Row-major 0/1 bytes.
struct BoolMatrix {
  int n = 0;
  std::vector<uint8_t> v;
  explicit BoolMatrix(int size = 0) : n(size), v(static_cast<size_t>(size) * size, 0) {}
  uint8_t& at(int r, int c) { return v[static_cast<size_t>(r) * n + c]; }
  uint8_t at(int r, int c) const { return v[static_cast<size_t>(r) * n + c]; }
  static BoolMatrix Identity(int size);
  bool operator==(const BoolMatrix& o) const = default;
};

// SuperSegments of order o: S = binarise(B M) with B = binarise(A^o) (paper eq. 1): row s is the OR of the
// base segments u with B[s, u] = 1.
RegionSet ExpandRegions(const BoolMatrix& B, const RegionSet& base);

// binarise(A^o) by repeated boolean products (o >= 1); o = 0 gives the identity (no neighbours).
BoolMatrix MatrixPowerBool(const BoolMatrix& A, int order);

}  // namespace vpr
