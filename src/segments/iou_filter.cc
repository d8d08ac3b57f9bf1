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

std::vector<int> IouFilterKept(const RegionSet& masks, double psi) {
  if (!(psi >= 0.0 && psi <= 1.0)) ThrowConfig("iou_filter.psi = {}: expected a number in [0, 1] (1 = off)", psi);
  const int S = masks.rows();
  std::vector<int64_t> area(S);
  for (int s = 0; s < S; ++s) area[s] = masks.RowCount(s);
  std::vector<int> order(S);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[a] > area[b]; });
  std::vector<int> kept;
  for (int s : order) {
    bool drop = false;
    for (int k : kept) {
      const int64_t inter = IntersectionCount(masks, s, masks, k);
      const int64_t uni = area[s] + area[k] - inter;
      // IoU > psi, compared without division (an empty union is IoU 0).
      if (uni > 0 && static_cast<double>(inter) > psi * static_cast<double>(uni)) {
        drop = true;
        break;
      }
    }
    if (!drop) kept.push_back(s);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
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
