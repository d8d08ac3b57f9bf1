// OpenBLAS thread control. OpenBLAS keeps one process-wide thread count; code that runs GEMMs on its own
// worker threads (search/flat_index.cc) sets it to 1 for the duration so that every product is computed by
// the calling thread alone: results then do not depend on how many threads the process uses.
#pragma once

#include <string>

namespace vpr {

// Current OpenBLAS thread count (openblas_get_num_threads).
int BlasThreads();
// Sets the OpenBLAS thread count; n must be >= 1 (ConfigError otherwise).
void SetBlasThreads(int n);
// Name of the OpenBLAS kernel family in use (openblas_get_corename, e.g. "Haswell") and its build config.
std::string BlasCoreName();
std::string BlasConfig();

// Sets the OpenBLAS thread count for the lifetime of the object and restores the previous value after.
// Scopes must nest (LIFO); two scopes alive at once on different threads race on the one global value.
class ScopedBlasThreads {
 public:
  explicit ScopedBlasThreads(int n);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;

 private:
  int previous_;
};

}  // namespace vpr
