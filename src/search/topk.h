// Per-row candidate selection for top-k search.
//
// TopKRows keeps, for every row, all candidates whose distance is within `margin` of the running k-th smallest
// distance of that row (margin 0: the k smallest plus anything tied with the k-th). The flat index screens with
// fast but position-dependent BLAS distances and uses the margin to cover their rounding error, then recomputes
// the survivors exactly (search/flat_index.cc). Rows hold a buffer of `capacity` > k slots: candidates are
// appended until it is full, then nth_element finds the k-th smallest, the bound becomes that value plus the
// margin, and everything above the bound is dropped; later candidates above the bound are rejected with one
// comparison, the common case once a row has seen a few hundred database vectors. A row whose band of
// near-ties outgrows the buffer gets a larger one, so nothing within the margin is ever lost.
//
// SelectTopK then orders candidates by the total order (distance, id): the result is unique whatever order the
// candidates arrived in, and equal distances come out by ascending id as faiss 1.7.3 returns them (fixture
// README, "Ties in this set").
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace vpr {

struct Neighbor {
  float dist;
  int64_t id;
};

inline bool NeighborLess(const Neighbor& a, const Neighbor& b) {
  return a.dist < b.dist || (a.dist == b.dist && a.id < b.id);
}

// Sorts the k smallest of `cands` by (dist, id) to its front and writes them to dist[0..k), id[0..k); missing
// slots get +inf / -1.
void SelectTopK(std::span<Neighbor> cands, int k, float* dist, int64_t* id);

class TopKRows {
 public:
  // capacity = k + max(k, 32) unless given (must be > k).
  TopKRows(int64_t rows, int k, int capacity = 0);

  int64_t rows() const { return static_cast<int64_t>(rows_.size()); }
  int k() const { return k_; }

  // Clears every row and sets its margin to 0 (keeps the memory).
  void Reset();
  // Margin of row r (>= 0), set before the row's first Push.
  void SetMargin(int64_t r, float margin);

  // Candidates with dist > bound(r) are rejected. +inf until the row has been pruned once.
  float bound(int64_t r) const { return rows_[static_cast<size_t>(r)].bound; }

  void Push(int64_t r, float dist, int64_t id) {
    Row& row = rows_[static_cast<size_t>(r)];
    if (!(dist <= row.bound)) return;
    row.cands.push_back(Neighbor{dist, id});
    if (row.cands.size() >= row.limit) Prune(row);
  }

  // Bulk form for a row's first block(s): candidates (dist[j], id0 + j), j < n. While the row has no bound yet,
  // one selection over the block's distances (in `scratch`) sets it at once and only the candidates within it
  // are stored: much cheaper than filling the buffer and pruning it repeatedly.
  void PushBlock(int64_t r, const float* dist, int64_t n, int64_t id0, std::vector<float>& scratch);

  // The surviving candidates of row r (unordered): a superset of the k smallest and of every candidate within
  // the margin of the k-th smallest.
  std::span<Neighbor> Candidates(int64_t r);

  // SelectTopK over Candidates(r).
  void Finish(int64_t r, float* dist, int64_t* id) { SelectTopK(Candidates(r), k_, dist, id); }

 private:
  struct Row {
    std::vector<Neighbor> cands;
    size_t limit = 0;
    float bound = std::numeric_limits<float>::infinity();
    float margin = 0.0f;
  };
  void Prune(Row& row);

  int k_;
  size_t cap_;
  std::vector<Row> rows_;
};

}  // namespace vpr
