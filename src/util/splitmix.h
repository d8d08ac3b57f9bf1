// A small, fully specified random stream for seeded choices outside the synthetic world generator
// (synth/rng.h): SplitMix64 (Steele, Lea, Flood 2014) with an unbiased bounded draw. No std:: distribution is
// involved, so the same seed gives the same draws with any standard library, on any thread.
#pragma once

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string_view>
#include <vector>

namespace vpr {

class SplitMix {
 public:
  explicit SplitMix(uint64_t seed) : state_(seed) {}
  // An independent stream for (seed, tag, a, b): e.g. (seed, "db", image index).
  SplitMix(uint64_t seed, std::string_view tag, uint64_t a = 0, uint64_t b = 0) : state_(seed) {
    uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a of the tag
    for (unsigned char c : tag) h = (h ^ c) * 0x100000001b3ULL;
    state_ = Next() ^ h;
    state_ = Next() ^ a;
    state_ = Next() ^ b;
  }
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n), n >= 1 (rejection of the top partial range: no modulo bias).
  uint64_t Below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x;
    do x = Next();
    while (x >= limit);
    return x % n;
  }
  // k distinct values of [0, n) uniformly (partial Fisher-Yates, O(n) memory), in draw order.
  std::vector<int64_t> Sample(int64_t n, int64_t k) {
    std::vector<int64_t> v(static_cast<size_t>(n));
    std::iota(v.begin(), v.end(), int64_t{0});
    k = std::min(k, n);
    for (int64_t i = 0; i < k; ++i) std::swap(v[i], v[i + static_cast<int64_t>(Below(static_cast<uint64_t>(n - i)))]);
    v.resize(static_cast<size_t>(k));
    return v;
  }

 private:
  uint64_t state_;
};

}  // namespace vpr
