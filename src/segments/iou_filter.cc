#include "segments/iou_filter.h"

#include <algorithm>
#include <bit>
#include <numeric>

#include "util/error.h"

namespace vpr {

int64_t IntersectionCount(const RegionSet& a, int ra, const RegionSet& b, int rb) {
  VPR_CHECK(a.cols() == b.cols(), "IoU of rows of {} and {} columns", a.cols(), b.cols());
  const uint64_t* x = a.Row(ra);
  const uint64_t* y = b.Row(rb);
  int64_t n = 0;
  for (int i = 0; i < a.words_per_row(); ++i) n += std::popcount(x[i] & y[i]);
  return n;
}

IouTable MakeIouTable(const RegionSet& masks) {
  const int S = masks.rows();
  const int W = masks.words_per_row();
  IouTable t;
  t.area.resize(S);
  // First and last non-zero word of each row: rows whose ranges do not overlap cannot intersect, and the
  // popcount of the others runs over the common range only.
  std::vector<int> first(S, W), last(S, -1);
  for (int s = 0; s < S; ++s) {
    t.area[s] = masks.RowCount(s);
    const uint64_t* x = masks.Row(s);
    for (int i = 0; i < W; ++i)
      if (x[i]) {
        if (first[s] == W) first[s] = i;
        last[s] = i;
      }
  }
  for (int a = 0; a < S; ++a)
    for (int b = a + 1; b < S; ++b) {
      const int lo = std::max(first[a], first[b]), hi = std::min(last[a], last[b]);
      if (lo > hi) continue;
      const uint64_t* x = masks.Row(a);
      const uint64_t* y = masks.Row(b);
      int64_t n = 0;
      for (int i = lo; i <= hi; ++i) n += std::popcount(x[i] & y[i]);
      if (n > 0) t.pairs.push_back({a, b, n});
    }
  return t;
}

std::vector<int> IouFilterKept(const IouTable& t, double psi) {
  if (!(psi >= 0.0 && psi <= 1.0)) ThrowConfig("iou_filter.psi = {}: expected a number in [0, 1] (1 = off)", psi);
  const int S = t.size();
  // Dense intersections of this image (S is at most a few thousand regions).
  std::vector<int64_t> inter(static_cast<size_t>(S) * S, 0);
  for (const IouPair& p : t.pairs) {
    VPR_CHECK(p.a >= 0 && p.b >= 0 && p.a < S && p.b < S, "IoU table pair ({}, {}) outside {} regions", p.a, p.b, S);
    inter[static_cast<size_t>(p.a) * S + p.b] = inter[static_cast<size_t>(p.b) * S + p.a] = p.inter;
  }
  const std::vector<int64_t>& area = t.area;
  std::vector<int> order(S);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[a] > area[b]; });
  std::vector<int> kept;
  for (int s : order) {
    bool drop = false;
    for (int k : kept) {
      const int64_t in = inter[static_cast<size_t>(s) * S + k];
      const int64_t uni = area[s] + area[k] - in;
      // IoU > psi, compared without division (an empty union is IoU 0).
      if (uni > 0 && static_cast<double>(in) > psi * static_cast<double>(uni)) {
        drop = true;
        break;
      }
    }
    if (!drop) kept.push_back(s);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

std::vector<int> IouFilterKept(const RegionSet& masks, double psi) {
  if (!(psi >= 0.0 && psi <= 1.0)) ThrowConfig("iou_filter.psi = {}: expected a number in [0, 1] (1 = off)", psi);
  return IouFilterKept(MakeIouTable(masks), psi);
}

RegionSet SuperSegmentPixelMasks(const ImageMasks& masks, const BoolMatrix& expansion) {
  const int S = static_cast<int>(masks.count());
  VPR_CHECK(expansion.n == S, "image '{}': expansion {}x{} for {} masks", masks.image, expansion.n, expansion.n, S);
  const int P = masks.height * masks.width;
  RegionSet base(S, P);
  for (int s = 0; s < S; ++s) {
    const uint8_t* m = masks.mask(s);
    for (int p = 0; p < P; ++p)
      if (m[p]) base.Set(s, p);
  }
  return ExpandRegions(expansion, base);
}

}  // namespace vpr
