// Randomized block Krylov PCA solver (Musco & Musco, "Randomized block Krylov methods for stronger and faster
// approximate singular value decomposition", NeurIPS 2015), laid out for a 50,000 x 49,152 float32 sample
// matrix on a small machine:
//  * every product with X is a float32 sgemm on the caller's (centred) buffer; nothing n x d is copied;
//  * the basis Q = [Q_0 .. Q_q] (n x at most (q+1) b) is kept in float32 and orthonormalised block by block:
//    block classical Gram-Schmidt twice against the earlier blocks, each projection followed by a
//    rank-revealing SVQB whose Gram and eigen matrices are float64 (b x b), so no n x b float64 copy exists.
//    Directions of a new block that lie (numerically) inside the basis are dropped (deflation), so a block
//    may be narrower than b and the iteration stops early once the Krylov space is exhausted;
//  * B^T = X^T Q (d x (q+1) b) costs one extra block: its first q blocks are the Z_i = X^T Q_{i-1} that the
//    iteration computes anyway; X is read 2 (q + 1) times with b columns each;
//  * the Rayleigh-Ritz step is the float64 eigendecomposition of the square Gram matrix B B^T of the basis.
// Every reduction runs on fixed partitions (DetGemm, DetSyrkUpper), so the result is the same at any thread
// count.
#include <cmath>

#include "aggregate/pca_internal.h"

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

// Column norms (float64) of the column-major float n x b block y.
std::vector<double> ColumnNorms(const float* y, int64_t n, int64_t b, int threads) {
  std::vector<double> norm(static_cast<size_t>(b));
  ForChunks(b, 16, threads, [&](int64_t, int64_t c0, int64_t c1) {
    for (int64_t c = c0; c < c1; ++c) {
      double ss = 0;
      for (int64_t i = 0; i < n; ++i) ss += double{y[c * n + i]} * y[c * n + i];
      norm[c] = std::sqrt(ss);
    }
  });
  return norm;
}

// Rank-revealing orthonormalisation of the column-major float n x b block y in place: scaled SVQB (Stathopoulos
// & Wu 2002). With D = diag(ref_norm) and D^-1 (y^T y) D^-1 = V L V^T (float64), the directions with
// L > tol^2 are kept and y <- y D^-1 V_K L_K^-1/2 (float64 per row block, rounded to float32) fills the first
// r = |K| columns, largest first. tol is relative to each column's reference norm, the scale at which float32
// errors of the products that made y arise. Unlike Cholesky QR this neither fails nor amplifies noise on a
// rank-deficient block: the noise directions are dropped. Returns r.
int64_t Svqb(float* y, int64_t n, int64_t b, const std::vector<double>& ref_norm, double tol, int threads) {
  std::vector<double> g, buf, lambda, v;
  GramUpper(y, n, b, n, g, buf, threads);
  std::vector<double> inv(static_cast<size_t>(b));
  for (int64_t c = 0; c < b; ++c) inv[c] = ref_norm[c] > 0 ? 1.0 / ref_norm[c] : 0.0;  // a zero column is dropped
  for (int64_t j = 0; j < b; ++j)
    for (int64_t i = 0; i <= j; ++i) g[j * b + i] *= inv[i] * inv[j];
  TopEigen(g, b, b, lambda, v);  // descending
  int64_t r = 0;
  while (r < b && lambda[r] > tol * tol) ++r;
  v.resize(static_cast<size_t>(b * r));
  for (int64_t c = 0; c < r; ++c)
    for (int64_t j = 0; j < b; ++j) v[c * b + j] *= inv[j] / std::sqrt(lambda[c]);
  // In place: TimesSmall copies each row block to float64 before fn overwrites its first r columns.
  TimesSmall(y, n, n, b, v, r, threads, [&](int64_t r0, int64_t h, const double* out) {
    for (int64_t c = 0; c < r; ++c)
      for (int64_t i = 0; i < h; ++i) y[c * n + r0 + i] = static_cast<float>(out[c * h + i]);
  });
  return r;
}

// Y (n x b) <- Y - Q Q^T Y for the orthonormal float n x m basis Q.
void ProjectOut(const float* q, int64_t n, int64_t m, float* y, int64_t b, int threads) {
  if (m == 0) return;
  std::vector<float> c(static_cast<size_t>(m * b));
  DetGemm(CblasTrans, CblasNoTrans, m, b, n, 1.0f, q, n, y, n, 0.0f, c.data(), m, threads, 256);
  DetGemm(CblasNoTrans, CblasNoTrans, n, b, m, -1.0f, q, n, c.data(), m, 1.0f, y, n, threads);
}

// Deflation tolerance of the first round: a direction of the new block whose part outside span(Q) is below
// 1e-4 of the block's column norms is (numerically) inside the basis already. The float32 products that
// formed the block and the projection leave errors of about 1e-6 of those norms (n, m up to ~5e4); keeping
// such a direction would normalise mostly error, i.e. bring basis directions back (the failure this replaces:
// max |Q_i^T Q_j| = 0.2..1 on the order-0..2 fixtures with a shifted Cholesky QR). Block 0 has no basis to
// lose orthogonality against, only its own conditioning: its directions are kept down to CheckRank's 1e-6.
constexpr double kDeflationTol = 1e-4;
constexpr double kFirstBlockTol = 1e-6;
// Second round: what survived the first has at most ~1e-2 of its norm along Q, so its remainder is near 1; a
// remainder below 1/2 can only be error and is dropped ("twice is enough": Giraud, Langou & Rozloznik 2005).
constexpr double kSecondRoundTol = 0.5;

// The part of the new Krylov block y (n x b) outside the orthonormal basis q (n x m), orthonormalised in place
// into y's first r columns (r returned, r = 0 when the block adds nothing): block classical Gram-Schmidt twice
// (BCGS2), each projection followed by a rank-revealing SVQB. Deflation is what makes a basis whose Krylov space
// is exhausted (data rank below (q + 1) b, converged directions) stay orthonormal in float32.
int64_t OrthonormalizeBlock(const float* q, int64_t n, int64_t m, float* y, int64_t b, int threads) {
  std::vector<double> ref = ColumnNorms(y, n, b, threads);
  ProjectOut(q, n, m, y, b, threads);
  int64_t r = Svqb(y, n, b, ref, m == 0 ? kFirstBlockTol : kDeflationTol, threads);
  if (r == 0) return 0;
  ProjectOut(q, n, m, y, r, threads);
  ref.assign(static_cast<size_t>(r), 1.0);
  return Svqb(y, n, r, ref, kSecondRoundTol, threads);
}

}  // namespace

Svd BlockKrylov(const float* x, int64_t n, int64_t d, int64_t k, int64_t b, int q, int start_iterations,
                uint64_t seed, int threads, StageTimer& timer) {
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
  // X is row-major n x d = column-major d x n: X W is Trans, X^T Q is NoTrans. Blocks keep their deflated
  // widths: block i spans basis (and B^T) columns [begin, m).
  DetGemm(CblasTrans, CblasNoTrans, n, b, d, 1.0f, x, d, bt.data(), d, 0.0f, basis.data(), n, threads);
  int64_t begin = 0, m = OrthonormalizeBlock(nullptr, n, 0, basis.data(), b, threads);
  timer.Done("krylov block 0");
  // Subspace iteration on the start block before the Krylov blocks: raises the polynomial degree of the space
  // (2 (s + q) + 1) without widening the basis, which is what full-size memory limits. Z only needs a
  // well-conditioned basis of its span (one SVQB); Y is the next block 0, orthonormalised in full.
  for (int it = 1; it <= start_iterations && m > 0; ++it) {
    DetGemm(CblasNoTrans, CblasNoTrans, d, m, n, 1.0f, x, d, basis.data(), n, 0.0f, bt.data(), d, threads);
    const int64_t w = Svqb(bt.data(), d, m, ColumnNorms(bt.data(), d, m, threads), kFirstBlockTol, threads);
    DetGemm(CblasTrans, CblasNoTrans, n, w, d, 1.0f, x, d, bt.data(), d, 0.0f, basis.data(), n, threads);
    m = OrthonormalizeBlock(nullptr, n, 0, basis.data(), w, threads);
    timer.Done(fmt::format("start iteration {}", it));
  }
  LogDebug("PCA block Krylov: block 0 keeps {} of {} directions", m, b);
  for (int i = 1; i <= q && m > begin; ++i) {
    const int64_t w = m - begin;
    float* z = bt.data() + begin * d;  // Z_i = X^T Q_{i-1}: also B^T's columns of block i - 1
    DetGemm(CblasNoTrans, CblasNoTrans, d, w, n, 1.0f, x, d, basis.data() + begin * n, n, 0.0f, z, d, threads);
    float* y = basis.data() + m * n;
    DetGemm(CblasTrans, CblasNoTrans, n, w, d, 1.0f, x, d, z, d, 0.0f, y, n, threads);
    const int64_t r = OrthonormalizeBlock(basis.data(), n, m, y, w, threads);
    LogDebug("PCA block Krylov: block {} keeps {} of {} directions", i, r, w);
    begin = m;
    m += r;
    timer.Done(fmt::format("krylov block {}", i));
  }
  if (m > begin)  // else the last block added nothing: the Krylov space is invariant, B^T is complete
    DetGemm(CblasNoTrans, CblasNoTrans, d, m - begin, n, 1.0f, x, d, basis.data() + begin * n, n, 0.0f,
            bt.data() + begin * d, d, threads);
  timer.Done("projection B = Q^T X");
  if (m < k)
    Throw("PCA fit: the centred {} x {} data have numerical rank {} < n_components = {} (block Krylov basis of {} "
          "directions); use fewer components",
          n, d, m, k, m);
  // Rayleigh-Ritz: B B^T = Ur S^2 Ur^T (m x m, float64); V = B^T Ur S^-1, U = Q Ur.
  std::vector<double> g, buf, lambda, ur;
  GramUpper(bt.data(), d, m, d, g, buf, threads);
  std::vector<double>().swap(buf);
  TopEigen(g, m, k, lambda, ur);
  std::vector<double>().swap(g);
  Svd r;
  r.basis_dim = m;
  r.s.resize(static_cast<size_t>(k));
  for (int64_t c = 0; c < k; ++c) r.s[c] = std::sqrt(std::max(lambda[c], 0.0));
  CheckRank(r.s, n, d);
  timer.Done("small eigenproblem");
  FlipTracker flip(k);
  TimesSmall(basis.data(), n, n, m, ur, k, threads, [&](int64_t, int64_t h, const double* u) { flip.Update(u, h, h); });
  r.sign = flip.sign;
  std::vector<float>().swap(basis);  // (= {} would keep the capacity)
  timer.Done("signs");
  for (int64_t c = 0; c < k; ++c)
    for (int64_t j = 0; j < m; ++j) ur[c * m + j] /= r.s[c];
  r.vt.assign(static_cast<size_t>(d * k), 0.0);
  TimesSmall(bt.data(), d, d, m, ur, k, threads, [&](int64_t r0, int64_t h, const double* v) {
    for (int64_t c = 0; c < k; ++c) std::copy_n(v + c * h, h, r.vt.data() + c * d + r0);
  });
  timer.Done("components");
  return r;
}

}  // namespace vpr::pca_internal
