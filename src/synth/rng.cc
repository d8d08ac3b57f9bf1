#include "synth/rng.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_set>

#include "util/error.h"

namespace vpr::synth {

namespace {
uint64_t Mix(uint64_t z) {  // SplitMix64 finaliser
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

uint64_t StreamSeed(uint64_t seed, std::string_view tag, uint64_t a, uint64_t b, uint64_t c) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : tag) h = (h ^ ch) * 0x100000001b3ULL;
  uint64_t z = Mix(seed ^ Mix(h));
  z = Mix(z ^ a);
  z = Mix(z ^ (b + 0x632be59bd9b4e019ULL));
  return Mix(z ^ (c + 0x8cb92ba72f3d8dd7ULL));
}

uint64_t Rng::Index(uint64_t n) {
  VPR_CHECK(n >= 1, "Rng::Index needs n >= 1");
  // Largest multiple of n that fits in 2^64: values at or above it are rejected so every residue is equally
  // likely.
  const uint64_t limit = n * (UINT64_MAX / n);
  uint64_t x;
  do x = engine_();
  while (x >= limit);
  return x % n;
}

double Rng::Normal() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - Uniform();  // (0, 1]: log is finite
  const double u2 = Uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double t = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(t);
  have_spare_ = true;
  return r * std::cos(t);
}

void Rng::UnitVector(int dim, double* out) {
  double n2 = 0;
  do {
    n2 = 0;
    for (int d = 0; d < dim; ++d) {
      out[d] = Normal();
      n2 += out[d] * out[d];
    }
  } while (n2 < 1e-20);
  const double inv = 1.0 / std::sqrt(n2);
  for (int d = 0; d < dim; ++d) out[d] *= inv;
}

std::vector<uint64_t> Rng::Sample(uint64_t n, uint64_t k) {
  VPR_CHECK(k <= n, "cannot sample {} distinct values from {}", k, n);
  // Floyd's algorithm: k draws, O(k) memory; the set's iteration order is never used (sorted below).
  std::unordered_set<uint64_t> chosen;
  chosen.reserve(k * 2);
  for (uint64_t j = n - k; j < n; ++j) {
    const uint64_t t = Index(j + 1);
    if (!chosen.insert(t).second) chosen.insert(j);
  }
  std::vector<uint64_t> out(chosen.begin(), chosen.end());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace vpr::synth
