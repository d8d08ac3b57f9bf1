// Internals of the PCA fit shared by its solvers (pca.cc: exact and subspace iteration; pca_krylov.cc: block
// Krylov). Not part of the library's interface.
#pragma once

#include <cblas.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "aggregate/pca.h"
#include "util/error.h"
#include "util/log.h"
#include "util/progress.h"
#include "util/thread_pool.h"


// LAPACK (bundled in OpenBLAS; Debian ships no lapacke.h for it). Fortran calling convention: column-major
// arrays, arguments by pointer, hidden string lengths at the end.
extern "C" {
void dsyevr_(const char* jobz, const char* range, const char* uplo, const int* n, double* a, const int* lda,
             const double* vl, const double* vu, const int* il, const int* iu, const double* abstol, int* m,
             double* w, double* z, const int* ldz, int* isuppz, double* work, const int* lwork, int* iwork,
             const int* liwork, int* info, size_t, size_t, size_t);
void dgeqrf_(const int* m, const int* n, double* a, const int* lda, double* tau, double* work, const int* lwork,
             int* info);
void dorgqr_(const int* m, const int* n, const int* k, double* a, const int* lda, const double* tau, double* work,
             const int* lwork, int* info);
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info, size_t);
void dgesdd_(const char* jobz, const int* m, const int* n, double* a, const int* lda, double* s, double* u,
             const int* ldu, double* vt, const int* ldvt, double* work, const int* lwork, int* iwork, int* info,
             size_t);
}

namespace vpr::pca_internal {

inline int ToInt(int64_t v, const char* what) {
  if (v > std::numeric_limits<int>::max()) Throw("PCA: {} = {} exceeds the 32-bit BLAS/LAPACK index range", what, v);
  return static_cast<int>(v);
}

class StageTimer {
 public:
  StageTimer(PcaFitReport* report, Progress* progress)
      : report_(report), progress_(progress), start_(std::chrono::steady_clock::now()) {}
  void Done(const std::string& stage) {
    if (progress_) progress_->Tick();
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - start_).count();
    start_ = now;
    LogDebug("PCA fit: {} took {:.2f} s", stage, s);
    if (report_) report_->stage_seconds.emplace_back(stage, s);
  }

 private:
  PcaFitReport* report_;
  Progress* progress_;
  std::chrono::steady_clock::time_point start_;
};

// Fixed-size chunks of [0, n): the partition (and so every floating-point reduction built on it) does not
// depend on the number of threads.
template <typename Fn>
void ForChunks(int64_t n, int64_t chunk, int threads, Fn&& fn) {
  const int64_t chunks = (n + chunk - 1) / chunk;
  ParallelFor(static_cast<size_t>(chunks), threads, [&](size_t c, int) {
    const int64_t b = static_cast<int64_t>(c) * chunk;
    fn(static_cast<int64_t>(c), b, std::min(n, b + chunk));
  });
}

inline void Gemm(CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
                 int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  cblas_sgemm(CblasColMajor, ta, tb, ToInt(m, "GEMM m"), ToInt(n, "GEMM n"), ToInt(k, "GEMM k"), alpha, a,
              ToInt(lda, "GEMM lda"), b, ToInt(ldb, "GEMM ldb"), beta, c, ToInt(ldc, "GEMM ldc"));
}
inline void Gemm(CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int64_t m, int64_t n, int64_t k, double alpha,
                 const double* a, int64_t lda, const double* b, int64_t ldb, double beta, double* c, int64_t ldc) {
  cblas_dgemm(CblasColMajor, ta, tb, ToInt(m, "GEMM m"), ToInt(n, "GEMM n"), ToInt(k, "GEMM k"), alpha, a,
              ToInt(lda, "GEMM lda"), b, ToInt(ldb, "GEMM ldb"), beta, c, ToInt(ldc, "GEMM ldc"));
}

// Column-major C (m x n) = alpha op(A) op(B) + beta C with the rows of C cut into fixed blocks, each computed
// by one single-threaded BLAS call on one of our workers. OpenBLAS' own threading changes its blocking with
// the thread count (measured: sgemm results differ in the last bits between 1 and 2 threads), this does not.
// Callers hold a ScopedBlasThreads(1) guard.
template <typename T>
void DetGemm(CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int64_t m, int64_t n, int64_t k, T alpha, const T* a,
             int64_t lda, const T* b, int64_t ldb, T beta, T* c, int64_t ldc, int threads, int64_t block = 1024) {
  ForChunks(m, block, threads, [&](int64_t, int64_t i0, int64_t i1) {
    const T* ap = ta == CblasNoTrans ? a + i0 : a + i0 * lda;
    Gemm(ta, tb, i1 - i0, n, k, alpha, ap, lda, b, ldb, beta, c + i0, ldc);
  });
}

// Upper triangle (plus parts of the diagonal blocks' lower halves) of C += A^T A (trans: A is k x n) or
// C += A A^T (no trans: A is n x k), column-major, by fixed row blocks of C as in DetGemm.
void DetSyrkUpper(bool trans, int64_t n, int64_t k, const double* a, int64_t lda, double* c, int64_t ldc,
                  int threads);
// The k largest eigenpairs of the symmetric m x m column-major matrix A (upper triangle used), in
// DESCENDING order: w[k], z[m x k] column-major.
void TopEigen(std::vector<double>& a, int64_t m64, int64_t k64, std::vector<double>& w, std::vector<double>& z);

// svd_flip (u-based) state: for every component, the entry of largest |u| seen so far (first on ties).
struct FlipTracker {
  explicit FlipTracker(int64_t k) : best(static_cast<size_t>(k), -1.0), sign(static_cast<size_t>(k), 1) {}
  // u: rows x k column-major block of U (any positive scaling of the columns), rows in sample order.
  void Update(const double* u, int64_t rows, int64_t ld) {
    for (size_t c = 0; c < best.size(); ++c) {
      const double* col = u + static_cast<int64_t>(c) * ld;
      for (int64_t i = 0; i < rows; ++i) {
        if (std::abs(col[i]) > best[c]) {
          best[c] = std::abs(col[i]);
          sign[c] = col[i] < 0 ? -1 : 1;
        }
      }
    }
  }
  std::vector<double> best;
  std::vector<int> sign;
  int64_t basis_dim = 0;  // block Krylov: dimension of the (deflated) Krylov basis
};

// What every solver returns: descending singular values, right singular vectors (k x d row-major, i.e.
// d x k column-major), and the svd_flip signs computed from the left singular vectors.
struct Svd {
  std::vector<double> s;
  std::vector<double> vt;
  std::vector<int> sign;
  int64_t basis_dim = 0;  // block Krylov: dimension of the (deflated) Krylov basis
};


// Throws when a singular value is not above 1e-6 of the largest (numerical rank < k).
void CheckRank(const std::vector<double>& s, int64_t n, int64_t d);
// Rows [0, n) x columns [j0, j0 + w) of the row-major n x d float matrix into the row-major n x w double buffer
// `out`. Read column-major, the same call copies rows [j0, j0 + w) of a d-row matrix with n columns.
void ColumnBlockToDouble(const float* x, int64_t n, int64_t d, int64_t j0, int64_t w, double* out, int threads);

// Randomized block Krylov (pca_krylov.cc): blocks of b columns, depth q, the start block first refined by
// start_iterations subspace iterations, on the centred row-major n x d x.
Svd BlockKrylov(const float* x, int64_t n, int64_t d, int64_t k, int64_t b, int q, int start_iterations,
                uint64_t seed, int threads, StageTimer& timer);

}  // namespace vpr::pca_internal
