#include "util/blas.h"

#include <cblas.h>

#include <mutex>

#include "util/error.h"
#include "util/strings.h"

// Debian's OpenBLAS cblas.h declares these; other cblas.h variants (netlib) do not, and the symbols exist in
// every OpenBLAS build. Redeclaring a function with the same C signature is harmless.
extern "C" {
void openblas_set_num_threads(int num_threads);
int openblas_get_num_threads(void);
char* openblas_get_corename(void);
char* openblas_get_config(void);
}

namespace vpr {
namespace {
std::mutex& BlasMutex() {
  static std::mutex m;
  return m;
}
}  // namespace

int BlasThreads() {
  std::lock_guard<std::mutex> lock(BlasMutex());
  return openblas_get_num_threads();
}

void SetBlasThreads(int n) {
  if (n < 1) ThrowConfig("BLAS thread count must be >= 1, got {}", n);
  std::lock_guard<std::mutex> lock(BlasMutex());
  // Setting the value it already has is skipped: workers that all ask for 1 thread then never write the
  // global while other workers' GEMMs read it.
  if (openblas_get_num_threads() != n) openblas_set_num_threads(n);
}

std::string BlasCoreName() {
  const char* name = openblas_get_corename();
  return name ? std::string(name) : std::string("unknown");
}

std::string BlasConfig() {
  const char* cfg = openblas_get_config();
  return cfg ? Trim(cfg) : std::string("unknown");
}

ScopedBlasThreads::ScopedBlasThreads(int n) : previous_(BlasThreads()) { SetBlasThreads(n); }

ScopedBlasThreads::~ScopedBlasThreads() {
  std::lock_guard<std::mutex> lock(BlasMutex());
  if (openblas_get_num_threads() != previous_) openblas_set_num_threads(previous_);
}

}  // namespace vpr
