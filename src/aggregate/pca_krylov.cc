// Randomized block Krylov PCA solver (Musco & Musco, "Randomized block Krylov methods for stronger and faster
// approximate singular value decomposition", NeurIPS 2015), laid out for a 50,000 x 49,152 float32 sample
// matrix on a small machine:
//  * every product with X is a float32 sgemm on the caller's (centred) buffer; nothing n x d is copied;
//  * the basis Q = [Q_0 .. Q_q] (n x (q+1) b) is kept in float32 and orthonormalised block by block (block
//    classical Gram-Schmidt twice against the earlier blocks, each followed by a streamed Cholesky QR whose
//    Gram matrices are float64), so no n x b float64 copy exists;
//  * B^T = X^T Q (d x (q+1) b) costs one extra block: its first q blocks are the Z_i = X^T Q_{i-1} that the
//    iteration computes anyway; X is read 2 (q + 1) times with b columns each;
//  * the Rayleigh-Ritz step is the float64 eigendecomposition of the (q+1) b square Gram matrix B B^T.
// Every reduction runs on fixed partitions (DetGemm, DetSyrkUpper), so the result is the same at any thread
// count.
#include <cmath>

#include "aggregate/pca_internal.h"

extern "C" {
void dtrsm_(const char* side, const char* uplo, const char* transa, const char* diag, const int* m, const int* n,
            const double* alpha, const double* a, const int* lda, double* b, const int* ldb, size_t, size_t, size_t,
            size_t);
}

namespace vpr::pca_internal {
namespace {

constexpr int64_t kRowBlock = 1024;  // rows converted to float64 at a time (fixed: part of the reduction order)

// G (cols x cols, upper triangle) = A^T A in float64, by fixed row blocks of A.
void GramUpper(const float* a, int64_t rows, int64_t cols, int64_t lda, std::vector<double>& g,
               std::vector<double>& buf, int threads) {
  g.assign(static_cast<size_t>(cols * cols), 0.0);
  buf.resize(static_cast<size_t>(std::min(kRowBlock, rows) * cols));
  for (int64_t r0 = 0; r0 < rows; r0 += kRowBlock) {
    const int64_t h = std::min(kRowBlock, rows - r0);
    ColumnBlockToDouble(a, cols, lda, r0, h, buf.data(), threads);
    DetSyrkUpper(true, cols, h, buf.data(), h, g.data(), cols, threads);
  }
}

// Orthonormalises the columns of the column-major float rows x cols matrix a in place: shifted CholeskyQR3
// (Fukaya, Kannan, Nakatsukasa, Yamamoto & Yanagisawa 2020). The first pass adds a small shift to the Gram
// matrix so that its Cholesky factorisation cannot fail for an ill-conditioned (even rank-deficient) block;
// the two plain passes that follow restore orthonormality to float32 rounding (shifted = false: only those). A <- A R^-1 runs in float64
// per row block and is rounded to float32.
void StreamedCholeskyQr(float* a, int64_t rows, int64_t cols, int64_t lda, bool shifted, int threads) {
  const int nn = ToInt(cols, "QR columns");
  std::vector<double> g, buf;
  for (int pass = shifted ? 0 : 1; pass < 3; ++pass) {
    GramUpper(a, rows, cols, lda, g, buf, threads);
    if (pass == 0) {
      double trace = 0;
      for (int64_t j = 0; j < cols; ++j) trace += g[j * cols + j];
      const double shift = 11.0 * static_cast<double>(rows * cols + cols * (cols + 1)) *
                           std::numeric_limits<double>::epsilon() * trace;
      for (int64_t j = 0; j < cols; ++j) g[j * cols + j] += shift;
    }
    int info = 0;
    dpotrf_("U", &nn, g.data(), &nn, &info, 1);
    if (info != 0)
      Throw("PCA block Krylov: Cholesky QR pass {} failed on a {} x {} block (info = {}): the data are (numerically) "
            "of lower rank than the Krylov basis; use fewer components or a smaller krylov_depth",
            pass, rows, cols, info);
    for (int64_t r0 = 0; r0 < rows; r0 += kRowBlock) {
      const int64_t h = std::min(kRowBlock, rows - r0);
      ColumnBlockToDouble(a, cols, lda, r0, h, buf.data(), threads);
      ForChunks(h, 256, threads, [&](int64_t, int64_t i0, int64_t i1) {
        const int m = static_cast<int>(i1 - i0), ldb = static_cast<int>(h);
        const double one = 1.0;
        dtrsm_("R", "U", "N", "N", &m, &nn, &one, g.data(), &nn, buf.data() + i0, &ldb, 1, 1, 1, 1);
      });
      ForChunks(cols, 64, threads, [&](int64_t, int64_t c0, int64_t c1) {
        for (int64_t c = c0; c < c1; ++c)
          for (int64_t i = 0; i < h; ++i) a[c * lda + r0 + i] = static_cast<float>(buf[c * h + i]);
      });
    }
  }
}

// Y (n x b) <- Y - Q Q^T Y for the orthonormal float n x m basis Q.
void ProjectOut(const float* q, int64_t n, int64_t m, float* y, int64_t b, int threads) {
  std::vector<float> c(static_cast<size_t>(m * b));
  DetGemm(CblasTrans, CblasNoTrans, m, b, n, 1.0f, q, n, y, n, 0.0f, c.data(), m, threads, 256);
  DetGemm(CblasNoTrans, CblasNoTrans, n, b, m, -1.0f, q, n, c.data(), m, 1.0f, y, n, threads);
}

// The new Krylov block Y orthonormalised against the basis Q (n x m) and within itself: block classical
// Gram-Schmidt twice (BCGS2), each projection followed by a Cholesky QR. The second round matters once the
// block lies mostly in span(Q) (converged directions, or the data's rank exhausted): normalising the small
// remainder amplifies what the first projection left along Q, and the second projection removes it.
void OrthonormalizeBlock(const float* q, int64_t n, int64_t m, float* y, int64_t b, int threads) {
  for (int round = 0; round < 3; ++round) {
    ProjectOut(q, n, m, y, b, threads);
    StreamedCholeskyQr(y, n, b, n, round == 0, threads);
  }
}

// (rows x k, column-major float64) = rows of the float rows x K matrix a (leading dimension lda) times the
// float64 K x k matrix w, by fixed row blocks; fn(r0, h, block) receives each h x k block.
template <typename Fn>
void TimesSmall(const float* a, int64_t rows, int64_t lda, int64_t kk, const std::vector<double>& w, int64_t k,
                int threads, Fn&& fn) {
  std::vector<double> buf(static_cast<size_t>(std::min(kRowBlock, rows) * kk));
  std::vector<double> out(static_cast<size_t>(std::min(kRowBlock, rows) * k));
  for (int64_t r0 = 0; r0 < rows; r0 += kRowBlock) {
    const int64_t h = std::min(kRowBlock, rows - r0);
    ColumnBlockToDouble(a, kk, lda, r0, h, buf.data(), threads);
    DetGemm(CblasNoTrans, CblasNoTrans, h, k, kk, 1.0, buf.data(), h, w.data(), kk, 0.0, out.data(), h, threads, 256);
    fn(r0, h, out.data());
  }
}

}  // namespace

Svd BlockKrylov(const float* x, int64_t n, int64_t d, int64_t k, int64_t b, int q, uint64_t seed, int threads,
                StageTimer& timer) {
  const int64_t kk = b * (q + 1);
  std::vector<float> basis(static_cast<size_t>(n * kk));  // Q, column-major n x kk
  std::vector<float> bt(static_cast<size_t>(d * kk));     // B^T = X^T Q, column-major d x kk
  // Gaussian test matrix W (d x b), column c from its own stream, held in B^T's first block until Z_1
  // overwrites it.
  ParallelFor(static_cast<size_t>(b), threads, [&](size_t c, int) {
    GaussianStream g(DeriveSeed(seed, c));
    float* col = bt.data() + static_cast<int64_t>(c) * d;
    for (int64_t r = 0; r < d; ++r) col[r] = static_cast<float>(g.Next());
  });
  timer.Done("test matrix");
  // X is row-major n x d = column-major d x n: X W is Trans, X^T Q is NoTrans.
  DetGemm(CblasTrans, CblasNoTrans, n, b, d, 1.0f, x, d, bt.data(), d, 0.0f, basis.data(), n, threads);
  StreamedCholeskyQr(basis.data(), n, b, n, true, threads);
  timer.Done("krylov block 0");
  for (int i = 1; i <= q; ++i) {
    float* z = bt.data() + (i - 1) * b * d;
    DetGemm(CblasNoTrans, CblasNoTrans, d, b, n, 1.0f, x, d, basis.data() + (i - 1) * b * n, n, 0.0f, z, d, threads);
    float* y = basis.data() + i * b * n;
    DetGemm(CblasTrans, CblasNoTrans, n, b, d, 1.0f, x, d, z, d, 0.0f, y, n, threads);
    OrthonormalizeBlock(basis.data(), n, i * b, y, b, threads);
    timer.Done(fmt::format("krylov block {}", i));
  }
  DetGemm(CblasNoTrans, CblasNoTrans, d, b, n, 1.0f, x, d, basis.data() + q * b * n, n, 0.0f, bt.data() + q * b * d,
          d, threads);
  timer.Done("projection B = Q^T X");
  // Rayleigh-Ritz: B B^T = Ur S^2 Ur^T (kk x kk, float64); V = B^T Ur S^-1, U = Q Ur.
  std::vector<double> g, buf, lambda, ur;
  GramUpper(bt.data(), d, kk, d, g, buf, threads);
  std::vector<double>().swap(buf);
  TopEigen(g, kk, k, lambda, ur);
  std::vector<double>().swap(g);
  Svd r;
  r.s.resize(static_cast<size_t>(k));
  for (int64_t c = 0; c < k; ++c) r.s[c] = std::sqrt(std::max(lambda[c], 0.0));
  CheckRank(r.s, n, d);
  timer.Done("small eigenproblem");
  FlipTracker flip(k);
  TimesSmall(basis.data(), n, n, kk, ur, k, threads, [&](int64_t, int64_t h, const double* u) { flip.Update(u, h, h); });
  r.sign = flip.sign;
  std::vector<float>().swap(basis);  // (= {} would keep the capacity)
  timer.Done("signs");
  for (int64_t c = 0; c < k; ++c)
    for (int64_t j = 0; j < kk; ++j) ur[c * kk + j] /= r.s[c];
  r.vt.assign(static_cast<size_t>(d * k), 0.0);
  TimesSmall(bt.data(), d, d, kk, ur, k, threads, [&](int64_t r0, int64_t h, const double* v) {
    for (int64_t c = 0; c < k; ++c) std::copy_n(v + c * h, h, r.vt.data() + c * d + r0);
  });
  timer.Done("components");
  return r;
}

}  // namespace vpr::pca_internal
