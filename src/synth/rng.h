// Seeded random numbers for the synthetic world generator. Every draw goes through this class so that the
// same seed gives the same world with any C++ standard library: the std:: distributions (normal, uniform,
// shuffle) are implementation-defined algorithms, so only the engine (mt19937_64, fully specified by the
// standard) is used and the transforms are written out here.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

namespace vpr::synth {

// Seed of an independent stream: mixes the base seed with a stream tag and up to three indices
// (SplitMix64 finaliser on an FNV-1a hash of the tag), so e.g. image 7's masks never share draws with
// image 8's and an image can be regenerated alone, in any order, on any thread.
uint64_t StreamSeed(uint64_t seed, std::string_view tag, uint64_t a = 0, uint64_t b = 0, uint64_t c = 0);

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  Rng(uint64_t seed, std::string_view tag, uint64_t a = 0, uint64_t b = 0, uint64_t c = 0)
      : engine_(StreamSeed(seed, tag, a, b, c)) {}

  uint64_t Next() { return engine_(); }
  // [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Uniform integer in [0, n) (n >= 1), unbiased (rejection of the top partial range).
  uint64_t Index(uint64_t n);
  int Int(int lo, int hi_inclusive) { return lo + static_cast<int>(Index(static_cast<uint64_t>(hi_inclusive - lo) + 1)); }
  // Standard normal by the Box-Muller transform; the second value of each pair is kept for the next call.
  double Normal();
  // Fisher-Yates shuffle (own implementation: std::shuffle's draw order is library-specific).
  template <typename T>
  void Shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[Index(i)]);
  }
  // A uniformly random unit vector (normalised Gaussian).
  void UnitVector(int dim, double* out);
  // k distinct values of [0, n) in increasing order (k <= n).
  std::vector<uint64_t> Sample(uint64_t n, uint64_t k);

 private:
  std::mt19937_64 engine_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace vpr::synth
