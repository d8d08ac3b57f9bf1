#include "rank/rank.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "util/error.h"

namespace vpr {

void RankingOptions::Check() const {
  if (segments_per_query < 1) ThrowConfig("ranking.segments_per_query: {} must be >= 1", segments_per_query);
  if (top_k < 1) ThrowConfig("ranking.top_k: {} must be >= 1", top_k);
}

namespace {

// numpy 1.24 npysort/quicksort.cpp aquicksort_ for integer keys: median-of-3 quicksort down to partitions of
// 16 elements, then insertion sort; heapsort fallback past depth 2*floor(log2 n).
void AHeapSort(const int64_t* v, int64_t* tosort, int64_t n) {
  int64_t* a = tosort - 1;  // 1-based
  int64_t i, j, l, tmp;
  for (l = n >> 1; l > 0; --l) {
    tmp = a[l];
    for (i = l, j = l << 1; j <= n;) {
      if (j < n && v[a[j]] < v[a[j + 1]]) j += 1;
      if (v[tmp] < v[a[j]]) {
        a[i] = a[j];
        i = j;
        j += j;
      } else {
        break;
      }
    }
    a[i] = tmp;
  }
  for (; n > 1;) {
    tmp = a[n];
    a[n] = a[1];
    n -= 1;
    for (i = 1, j = 2; j <= n;) {
      if (j < n && v[a[j]] < v[a[j + 1]]) j++;
      if (v[tmp] < v[a[j]]) {
        a[i] = a[j];
        i = j;
        j += j;
      } else {
        break;
      }
    }
    a[i] = tmp;
  }
}

int MostSignificantBit(uint64_t n) {
  int depth = 0;
  while (n >>= 1) ++depth;
  return depth;
}

}  // namespace

std::vector<int64_t> NumpyArgsort(const std::vector<int64_t>& values) {
  const int64_t num = static_cast<int64_t>(values.size());
  std::vector<int64_t> idx(num);
  std::iota(idx.begin(), idx.end(), 0);
  if (num < 2) return idx;
  const int64_t* v = values.data();
  constexpr int kSmall = 15;
  int64_t* pl = idx.data();
  int64_t* pr = idx.data() + num - 1;
  std::vector<int64_t*> stack;
  std::vector<int> depth_stack;
  int cdepth = MostSignificantBit(static_cast<uint64_t>(num)) * 2;
  for (;;) {
    if (cdepth < 0) {
      AHeapSort(v, pl, pr - pl + 1);
    } else {
      while ((pr - pl) > kSmall) {
        int64_t* pm = pl + ((pr - pl) >> 1);
        if (v[*pm] < v[*pl]) std::swap(*pm, *pl);
        if (v[*pr] < v[*pm]) std::swap(*pr, *pm);
        if (v[*pm] < v[*pl]) std::swap(*pm, *pl);
        const int64_t vp = v[*pm];
        int64_t* pi = pl;
        int64_t* pj = pr - 1;
        std::swap(*pm, *pj);
        for (;;) {
          do ++pi;
          while (v[*pi] < vp);
          do --pj;
          while (vp < v[*pj]);
          if (pi >= pj) break;
          std::swap(*pi, *pj);
        }
        int64_t* pk = pr - 1;
        std::swap(*pi, *pk);
        // Push the larger partition, continue with the smaller one.
        if (pi - pl < pr - pi) {
          stack.push_back(pi + 1);
          stack.push_back(pr);
          pr = pi - 1;
        } else {
          stack.push_back(pl);
          stack.push_back(pi - 1);
          pl = pi + 1;
        }
        depth_stack.push_back(--cdepth);
      }
      // Insertion sort of the small partition.
      for (int64_t* pi = pl + 1; pi <= pr; ++pi) {
        const int64_t vi = *pi;
        const int64_t vp = v[vi];
        int64_t* pj = pi;
        int64_t* pk = pi - 1;
        while (pj > pl && vp < v[*pk]) *pj-- = *pk--;
        *pj = vi;
      }
    }
    if (stack.empty()) break;
    pr = stack.back();
    stack.pop_back();
    pl = stack.back();
    stack.pop_back();
    cdepth = depth_stack.back();
    depth_stack.pop_back();
  }
  return idx;
}

namespace {

// Images with >= 1 vote ranked by votes descending; ties as `ties` says. Mirrors
// segIdx[np.flip(np.argsort(votes[segIdx])[-n:])] with segIdx = images with votes > 0, ascending.
void RankByVotes(const std::unordered_map<int64_t, int64_t>& votes, int top_k, TieOrder ties,
                 std::vector<int64_t>& images, std::vector<double>& scores) {
  std::vector<int64_t> cand;
  cand.reserve(votes.size());
  for (const auto& [img, n] : votes)
    if (n > 0) cand.push_back(img);
  std::sort(cand.begin(), cand.end());
  std::vector<int64_t> order;
  if (ties == TieOrder::kNumpy) {
    std::vector<int64_t> counts(cand.size());
    for (size_t i = 0; i < cand.size(); ++i) counts[i] = votes.at(cand[i]);
    const std::vector<int64_t> asc = NumpyArgsort(counts);
    order.assign(asc.rbegin(), asc.rend());
  } else {
    order.resize(cand.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int64_t a, int64_t b) { return votes.at(cand[a]) > votes.at(cand[b]); });
  }
  for (size_t i = 0; i < order.size() && static_cast<int>(i) < top_k; ++i) {
    images.push_back(cand[order[i]]);
    scores.push_back(static_cast<double>(votes.at(cand[order[i]])));
  }
}

}  // namespace

Ranking RankImages(const SegmentMatches& m, const std::vector<int64_t>& query_offsets,
                   const std::vector<int64_t>& db_image_of, const RankingOptions& o) {
  o.Check();
  VPR_CHECK(!query_offsets.empty() && query_offsets.back() == m.rows,
            "query offsets end at {} but there are {} query segments", query_offsets.empty() ? -1 : query_offsets.back(),
            m.rows);
  const int kp = std::min(o.segments_per_query, m.k);
  if (o.segments_per_query > m.k)
    ThrowConfig("ranking.segments_per_query = {} but the search returned only k = {} matches per segment",
                o.segments_per_query, m.k);
  const int64_t nq = static_cast<int64_t>(query_offsets.size()) - 1;
  const int64_t ndb = static_cast<int64_t>(db_image_of.size());
  for (int64_t label : m.labels)
    if (label >= ndb) Throw("segment match {} is out of range: the database has {} segments", label, ndb);
  Ranking out;
  out.images.resize(nq);
  out.scores.resize(nq);

  // Similarities 2 - d^2 in float32 (= 2 cos for unit vectors), as the code computes them from faiss output.
  auto sim = [&](int64_t row, int j) { return 2.0f - m.distances[row * m.k + j]; };
  auto valid = [&](int64_t row, int j) { return m.labels[row * m.k + j] >= 0; };
  auto block_minmax = [&](int64_t r0, int64_t r1, float& lo, float& hi) {
    lo = std::numeric_limits<float>::infinity();
    hi = -std::numeric_limits<float>::infinity();
    for (int64_t r = r0; r < r1; ++r)
      for (int j = 0; j < kp; ++j)
        if (valid(r, j)) {
          lo = std::min(lo, sim(r, j));
          hi = std::max(hi, sim(r, j));
        }
  };
  float gmin = 0, gmax = 0;
  block_minmax(0, m.rows, gmin, gmax);
  out.sims_min = gmin;
  out.sims_max = gmax;

  for (int64_t q = 0; q < nq; ++q) {
    const int64_t r0 = query_offsets[q], r1 = query_offsets[q + 1];
    auto& images = out.images[q];
    auto& scores = out.scores[q];
    if (o.method == RankMethod::kSimw || o.method == RankMethod::kMaxSim) {
      float lo = gmin, hi = gmax;
      if (o.normalization == SimNormalization::kQuery) block_minmax(r0, r1, lo, hi);
      // Insertion-ordered accumulation, rank-major (rank 0 of every segment, then rank 1, ...), like the
      // code's weighted_borda_count over sims[segRange].T; Python floats (double) accumulate float32 weights.
      std::vector<int64_t> order;
      std::unordered_map<int64_t, double> score;
      for (int j = 0; j < kp; ++j)
        for (int64_t r = r0; r < r1; ++r) {
          if (!valid(r, j)) continue;
          const int64_t img = db_image_of[m.labels[r * m.k + j]];
          double w;
          if (o.method == RankMethod::kSimw) {
            // float32 arithmetic as numpy does on the float32 sims array; a degenerate range gives weight 1.
            w = hi > lo ? static_cast<double>((sim(r, j) - lo) / (hi - lo)) : 1.0;
          } else {
            w = sim(r, j);
          }
          auto [it, inserted] = score.try_emplace(img, o.method == RankMethod::kSimw ? 0.0 : -std::numeric_limits<double>::infinity());
          if (inserted) order.push_back(img);
          if (o.method == RankMethod::kSimw)
            it->second += w;
          else
            it->second = std::max(it->second, w);
        }
      // Python's sorted(..., reverse=True) is stable: equal scores keep first-insertion order.
      std::stable_sort(order.begin(), order.end(), [&](int64_t a, int64_t b) { return score[a] > score[b]; });
      for (size_t i = 0; i < order.size() && static_cast<int>(i) < o.top_k; ++i) {
        images.push_back(order[i]);
        scores.push_back(score[order[i]]);
      }
    } else {
      std::unordered_map<int64_t, int64_t> votes;
      const int depth = o.method == RankMethod::kMaxSeg ? 1 : kp;
      for (int64_t r = r0; r < r1; ++r)
        for (int j = 0; j < depth; ++j)
          if (valid(r, j)) ++votes[db_image_of[m.labels[r * m.k + j]]];
      RankByVotes(votes, o.top_k, o.ties, images, scores);
    }
  }
  return out;
}

}  // namespace vpr
