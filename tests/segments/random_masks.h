// Random SAM-like masks for the tests of the mask passes (grid pooling, centroids) against their per-pixel
// definitions: the edge cases first (empty, everything, one pixel in a corner), then rectangles and scattered
// pixels of any nonzero byte value (a mask byte counts as on when nonzero).
#pragma once

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>

#include "io/caches.h"

namespace vpr {

inline ImageMasks RandomMasks(int h, int w, int count, uint32_t seed) {
  ImageMasks m;
  m.image = "random_" + std::to_string(seed) + ".jpg";
  m.height = h;
  m.width = w;
  m.bits.assign(static_cast<size_t>(count) * h * w, 0);
  std::mt19937 rng(seed);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  const uint8_t values[] = {1, 1, 1, 255, 7};
  for (int s = 0; s < count; ++s) {
    m.keys.push_back(std::to_string(s));
    uint8_t* px = m.bits.data() + static_cast<size_t>(s) * h * w;
    switch (s) {
      case 0: break;                                          // empty
      case 1: std::fill(px, px + h * w, 1); break;            // everything
      case 2: px[h * w - 1] = 255; break;                     // the last pixel only
      default:
        if (s % 3 == 0) {  // scattered pixels
          for (int k = uniform(1, 40); k > 0; --k) px[uniform(0, h * w - 1)] = values[uniform(0, 4)];
        } else {  // a rectangle
          const int r0 = uniform(0, h - 1), r1 = uniform(r0, h - 1), c0 = uniform(0, w - 1), c1 = uniform(c0, w - 1);
          for (int r = r0; r <= r1; ++r) std::fill(px + r * w + c0, px + r * w + c1 + 1, values[uniform(0, 4)]);
        }
    }
  }
  return m;
}

}  // namespace vpr
