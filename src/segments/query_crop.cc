#include "segments/query_crop.h"

#include <cmath>

#include "util/error.h"

namespace vpr {

ImageMasks CropMasksToBox(const ImageMasks& masks, const std::array<double, 4>& box, ImageSize original) {
  const auto [x1, y1, x2, y2] = box;
  if (!(x1 <= x2 && y1 <= y2) || original.width < 1 || original.height < 1)
    ThrowInput("query '{}': crop box [{}, {}, {}, {}] (x1 y1 x2 y2) in a {}x{} image is not a box", masks.image, x1, y1,
               x2, y2, original.width, original.height);
  const int H = masks.height, W = masks.width;
  // Mask pixel c covers original x in [c, c+1) * original.width / W; its centre decides.
  auto inside = [](int i, int n, int orig, double lo, double hi) {
    const double centre = (i + 0.5) * orig / n;
    return centre >= lo && centre <= hi;
  };
  std::vector<uint8_t> col(W), row(H);
  for (int c = 0; c < W; ++c) col[c] = inside(c, W, original.width, x1, x2);
  for (int r = 0; r < H; ++r) row[r] = inside(r, H, original.height, y1, y2);
  ImageMasks out;
  out.image = masks.image;
  out.height = H;
  out.width = W;
  const size_t P = static_cast<size_t>(H) * W;
  std::vector<uint8_t> m(P);
  for (size_t s = 0; s < masks.count(); ++s) {
    const uint8_t* src = masks.mask(s);
    bool any = false;
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        const size_t p = static_cast<size_t>(r) * W + c;
        m[p] = src[p] && row[r] && col[c];
        any = any || m[p];
      }
    if (!any) continue;  // nothing of this mask is in the box
    out.keys.push_back(masks.keys[s]);
    out.bits.insert(out.bits.end(), m.begin(), m.end());
    if (!masks.meta.empty()) out.meta.push_back(masks.meta[s]);
  }
  return out;
}

}  // namespace vpr
