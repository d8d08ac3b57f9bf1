#include "search/topk.h"

#include <algorithm>

#include "util/error.h"

namespace vpr {

void SelectTopK(std::span<Neighbor> cands, int k, float* dist, int64_t* id) {
  const size_t m = std::min(cands.size(), static_cast<size_t>(k));
  std::partial_sort(cands.begin(), cands.begin() + static_cast<std::ptrdiff_t>(m), cands.end(), NeighborLess);
  for (size_t j = 0; j < m; ++j) {
    dist[j] = cands[j].dist;
    id[j] = cands[j].id;
  }
  for (size_t j = m; j < static_cast<size_t>(k); ++j) {
    dist[j] = std::numeric_limits<float>::infinity();
    id[j] = -1;
  }
}

TopKRows::TopKRows(int64_t rows, int k, int capacity) : k_(k) {
  if (rows < 0) ThrowConfig("TopKRows: rows must be >= 0, got {}", rows);
  if (k < 1) ThrowConfig("TopKRows: k must be >= 1, got {}", k);
  const int cap = capacity > 0 ? capacity : k + std::max(k, 32);
  if (cap <= k) ThrowConfig("TopKRows: capacity must exceed k = {}, got {}", k, cap);
  cap_ = static_cast<size_t>(cap);
  rows_.resize(static_cast<size_t>(rows));
  Reset();
}

void TopKRows::Reset() {
  for (Row& row : rows_) {
    row.cands.clear();
    row.cands.reserve(cap_);
    row.limit = cap_;
    row.bound = std::numeric_limits<float>::infinity();
    row.margin = 0.0f;
  }
}

void TopKRows::SetMargin(int64_t r, float margin) {
  if (!(margin >= 0.0f)) ThrowConfig("TopKRows: margin must be >= 0, got {}", margin);
  rows_[static_cast<size_t>(r)].margin = margin;
}

void TopKRows::Prune(Row& row) {
  auto& c = row.cands;
  // After nth_element, c[k-1] is the k-th smallest distance and c[0..k-1) are not larger. Ids do not matter
  // here: every candidate tied with the bound is kept.
  std::nth_element(c.begin(), c.begin() + (k_ - 1), c.end(),
                   [](const Neighbor& a, const Neighbor& b) { return a.dist < b.dist; });
  row.bound = c[static_cast<size_t>(k_ - 1)].dist + row.margin;
  const float bound = row.bound;
  const auto keep_end =
      std::partition(c.begin() + k_, c.end(), [bound](const Neighbor& n) { return n.dist <= bound; });
  c.erase(keep_end, c.end());
  // A wide band of near-ties keeps many candidates: give the row room for as many new ones again.
  row.limit = std::max(cap_, 2 * c.size());
}

void TopKRows::PushBlock(int64_t r, const float* dist, int64_t n, int64_t id0, std::vector<float>& scratch) {
  Row& row = rows_[static_cast<size_t>(r)];
  // The k-th smallest of this block is >= the k-th smallest of everything seen: a valid (first) bound.
  if (row.bound == std::numeric_limits<float>::infinity() && n >= k_) {
    scratch.assign(dist, dist + n);
    std::nth_element(scratch.begin(), scratch.begin() + (k_ - 1), scratch.end());
    row.bound = scratch[static_cast<size_t>(k_ - 1)] + row.margin;
  }
  for (int64_t j = 0; j < n; ++j) Push(r, dist[j], id0 + j);
}

std::span<Neighbor> TopKRows::Candidates(int64_t r) {
  Row& row = rows_[static_cast<size_t>(r)];
  if (row.cands.size() > static_cast<size_t>(k_)) Prune(row);
  return std::span<Neighbor>(row.cands);
}

}  // namespace vpr
