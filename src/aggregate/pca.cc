#include "aggregate/pca.h"
#include "aggregate/pca_internal.h"
#include "util/blas.h"

#include <cblas.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "util/error.h"
#include "util/log.h"
#include "util/progress.h"
#include "util/thread_pool.h"

namespace vpr {
namespace pca_internal {

void CheckFinite(const std::vector<float>& v, const char* field, int64_t cols) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      if (cols > 0)
        Throw("PCA model: {}[{}, {}] is {}", field, i / cols, i % cols, v[i]);
      Throw("PCA model: {}[{}] is {}", field, i, v[i]);
    }
  }
}

void CheckSize(const std::vector<float>& v, const char* field, int64_t expected, const char* expected_text,
               bool may_be_empty) {
  if (may_be_empty && v.empty()) return;
  if (static_cast<int64_t>(v.size()) != expected)
    Throw("PCA model: {} has {} values, expected {} = {}", field, v.size(), expected_text, expected);
}

// Upper triangle (plus parts of the diagonal blocks' lower halves) of C += A^T A (trans: A is k x n) or
// C += A A^T (no trans: A is n x k), column-major, by fixed row blocks of C as in DetGemm.
void DetSyrkUpper(bool trans, int64_t n, int64_t k, const double* a, int64_t lda, double* c, int64_t ldc,
                  int threads) {
  ForChunks(n, 256, threads, [&](int64_t, int64_t i0, int64_t i1) {
    if (trans)
      Gemm(CblasTrans, CblasNoTrans, i1 - i0, n - i0, k, 1.0, a + i0 * lda, lda, a + i0 * lda, lda, 1.0,
           c + i0 + i0 * ldc, ldc);
    else
      Gemm(CblasNoTrans, CblasTrans, i1 - i0, n - i0, k, 1.0, a + i0, lda, a + i0, lda, 1.0, c + i0 + i0 * ldc,
           ldc);
  });
}

// Householder QR (dgeqrf + dorgqr, single-threaded) of the column-major rows x cols matrix `a`, overwritten
// by its orthonormal factor Q.
void HouseholderQ(double* a, int64_t rows, int64_t cols) {
  const int m = ToInt(rows, "QR rows"), nn = ToInt(cols, "QR columns");
  std::vector<double> tau(static_cast<size_t>(cols));
  int info = 0, lwork = -1;
  double query = 0, query2 = 0;
  dgeqrf_(&m, &nn, a, &m, tau.data(), &query, &lwork, &info);
  dorgqr_(&m, &nn, &nn, a, &m, tau.data(), &query2, &lwork, &info);
  lwork = static_cast<int>(std::max(query, query2)) + 1;
  std::vector<double> work(static_cast<size_t>(lwork));
  dgeqrf_(&m, &nn, a, &m, tau.data(), work.data(), &lwork, &info);
  if (info != 0) Throw("PCA: LAPACK dgeqrf failed on a {} x {} matrix (info = {})", rows, cols, info);
  dorgqr_(&m, &nn, &nn, a, &m, tau.data(), work.data(), &lwork, &info);
  if (info != 0) Throw("PCA: LAPACK dorgqr failed on a {} x {} matrix (info = {})", rows, cols, info);
}

// CholeskyQR2 (Fukaya, Nakatsukasa et al. 2014; Yamamoto et al. 2015): twice A <- A R^-1 with R^T R = A^T A.
// All level-3 work on fixed row blocks, so it is parallel AND thread-count independent, unlike LAPACK's QR
// under OpenBLAS threads (about 3x faster than single-threaded dgeqrf+dorgqr here). It is accurate when
// cond(A) < ~1e7; returns false (A then garbage) when a Cholesky factorisation fails or the first pass left A
// far from orthonormal, and the caller falls back to Householder.
bool CholeskyQr2(double* a, int64_t rows, int64_t cols, int threads) {
  const int nn = ToInt(cols, "QR columns");
  std::vector<double> g(static_cast<size_t>(cols * cols));
  for (int pass = 0; pass < 2; ++pass) {
    std::fill(g.begin(), g.end(), 0.0);
    DetSyrkUpper(true, cols, rows, a, rows, g.data(), cols, threads);
    int info = 0;
    dpotrf_("U", &nn, g.data(), &nn, &info, 1);
    if (info != 0) return false;
    double dmin = std::numeric_limits<double>::infinity(), dmax = 0, off = 0;
    for (int64_t j = 0; j < cols; ++j) {
      const double r = g[j * cols + j];
      dmin = std::min(dmin, r);
      dmax = std::max(dmax, r);
      if (pass == 1) {
        off = std::max(off, std::abs(r - 1.0));
        for (int64_t i = 0; i < j; ++i) off = std::max(off, std::abs(g[j * cols + i]));
      }
    }
    if (!(dmin > 1e-7 * dmax)) return false;  // cond(A) >~ 1e7: the Gram matrix lost A's small directions
    if (pass == 1 && off > 0.1) return false;   // first pass not close enough to orthonormal
    ForChunks(rows, 1024, threads, [&](int64_t, int64_t i0, int64_t i1) {
      cblas_dtrsm(CblasColMajor, CblasRight, CblasUpper, CblasNoTrans, CblasNonUnit, static_cast<int>(i1 - i0), nn,
                  1.0, g.data(), nn, a + i0, ToInt(rows, "QR rows"));
    });
  }
  return true;
}

// Orthonormal basis of the columns of the rows x cols column-major float matrix A, overwritten by it
// (rounded to float); work64 receives the float64 basis.
void OrthonormalizeColumns(float* a, int64_t rows, int64_t cols, std::vector<double>& work64, int threads) {
  const int64_t total = rows * cols;
  work64.resize(static_cast<size_t>(total));
  auto load = [&] {
    ForChunks(total, int64_t{1} << 20, threads, [&](int64_t, int64_t b, int64_t e) {
      for (int64_t i = b; i < e; ++i) work64[i] = a[i];
    });
  };
  load();
  if (!CholeskyQr2(work64.data(), rows, cols, threads)) {
    LogDebug("PCA: CholeskyQR2 unsuitable for a {} x {} block (ill-conditioned), using Householder QR", rows, cols);
    load();
    HouseholderQ(work64.data(), rows, cols);
  }
  ForChunks(total, int64_t{1} << 20, threads, [&](int64_t, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) a[i] = static_cast<float>(work64[i]);
  });
}

// The k largest eigenpairs of the symmetric m x m column-major matrix A (upper triangle used), in
// DESCENDING order: w[k], z[m x k] column-major.
void TopEigen(std::vector<double>& a, int64_t m64, int64_t k64, std::vector<double>& w, std::vector<double>& z) {
  const int m = ToInt(m64, "eigenproblem size"), k = ToInt(k64, "n_components");
  const int il = m - k + 1, iu = m;
  const double vl = 0, vu = 0, abstol = std::numeric_limits<double>::min();  // most accurate (LAPACK docs)
  int found = 0, info = 0, lwork = -1, liwork = -1, iquery = 0;
  double query = 0;
  std::vector<double> wa(static_cast<size_t>(m));
  std::vector<double> za(static_cast<size_t>(m64 * k64));
  std::vector<int> isuppz(static_cast<size_t>(2 * std::max(1, k)));
  dsyevr_("V", "I", "U", &m, a.data(), &m, &vl, &vu, &il, &iu, &abstol, &found, wa.data(), za.data(), &m,
          isuppz.data(), &query, &lwork, &iquery, &liwork, &info, 1, 1, 1);
  lwork = static_cast<int>(query) + 1;
  liwork = iquery + 1;
  std::vector<double> work(static_cast<size_t>(lwork));
  std::vector<int> iwork(static_cast<size_t>(liwork));
  dsyevr_("V", "I", "U", &m, a.data(), &m, &vl, &vu, &il, &iu, &abstol, &found, wa.data(), za.data(), &m,
          isuppz.data(), work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1, 1);
  if (info != 0 || found != k)
    Throw("PCA: LAPACK dsyevr failed on a {} x {} matrix (info = {}, {} of {} eigenpairs found)", m, m, info, found,
          k);
  w.resize(static_cast<size_t>(k));
  z.resize(static_cast<size_t>(m64 * k64));
  for (int c = 0; c < k; ++c) {  // dsyevr returns ascending order
    const int src = k - 1 - c;
    w[c] = wa[src];
    std::copy_n(za.data() + static_cast<int64_t>(src) * m64, m64, z.data() + static_cast<int64_t>(c) * m64);
  }
}

void CheckRank(const std::vector<double>& s, int64_t n, int64_t d) {
  // Below 1e-6 of the largest singular value a float32 input is numerically rank deficient; whitening would
  // divide by (almost) zero.
  for (size_t c = 0; c < s.size(); ++c) {
    if (!(s[c] > 1e-6 * s[0]) || !std::isfinite(s[c]))
      Throw("PCA fit: the centred {} x {} data have numerical rank {} < n_components = {} (singular value {} is {} "
            "vs the largest {}); use fewer components",
            n, d, c, s.size(), c, s[c], s[0]);
  }
}

// Converts rows [0, n) x columns [j0, j0 + w) of the row-major n x d float matrix into the row-major
// n x w double buffer `out` (= the column-major w x n matrix of that block's transpose).
void ColumnBlockToDouble(const float* x, int64_t n, int64_t d, int64_t j0, int64_t w, double* out, int threads) {
  ForChunks(n, 256, threads, [&](int64_t, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const float* src = x + i * d + j0;
      double* dst = out + i * w;
      for (int64_t j = 0; j < w; ++j) dst[j] = src[j];
    }
  });
}

// Exact solver through the n x n Gram matrix G = Xc Xc^T = U S^2 U^T (n <= d); V^T = S^-1 U^T Xc.
Svd ExactGram(const float* x, int64_t n, int64_t d, int64_t k, int threads, StageTimer& timer) {
  // Wide column blocks (up to 256 MB of float64): each block re-reads and re-writes all of G.
  const int64_t bw = std::min(d, std::max<int64_t>(256, (int64_t{1} << 25) / n));
  std::vector<double> buf(static_cast<size_t>(n * bw));
  std::vector<double> g(static_cast<size_t>(n * n), 0.0);
  for (int64_t j0 = 0; j0 < d; j0 += bw) {
    const int64_t w = std::min(bw, d - j0);
    ColumnBlockToDouble(x, n, d, j0, w, buf.data(), threads);
    DetSyrkUpper(true, n, w, buf.data(), w, g.data(), n, threads);
  }
  timer.Done("gram matrix");
  std::vector<double> lambda, u;
  TopEigen(g, n, k, lambda, u);
  g = {};
  timer.Done("eigendecomposition");
  Svd r;
  r.s.resize(static_cast<size_t>(k));
  for (int64_t c = 0; c < k; ++c) r.s[c] = std::sqrt(std::max(lambda[c], 0.0));
  CheckRank(r.s, n, d);
  FlipTracker flip(k);
  flip.Update(u.data(), n, n);
  r.sign.assign(static_cast<size_t>(k), 1);  // the svd_flip signs are folded into the components below
  for (int64_t c = 0; c < k; ++c) {  // sign / S folded into U: the next product gives the signed components
    const double f = flip.sign[c] / r.s[c];
    for (int64_t i = 0; i < n; ++i) u[c * n + i] *= f;
  }
  r.vt.assign(static_cast<size_t>(d * k), 0.0);
  for (int64_t j0 = 0; j0 < d; j0 += bw) {
    const int64_t w = std::min(bw, d - j0);
    ColumnBlockToDouble(x, n, d, j0, w, buf.data(), threads);
    // vt (d x k column-major) rows j0..j0+w = block^T (w x n) * U (n x k)
    DetGemm(CblasNoTrans, CblasNoTrans, w, k, n, 1.0, buf.data(), w, u.data(), n, 0.0, r.vt.data() + j0, d, threads,
            64);
  }
  timer.Done("components");
  return r;
}

// Exact solver through the d x d covariance C = Xc^T Xc = V S^2 V^T (d < n); signs from U = Xc V (streamed).
Svd ExactCovariance(const float* x, int64_t n, int64_t d, int64_t k, int threads, StageTimer& timer) {
  const int64_t bh = std::min(n, std::max<int64_t>(512, (int64_t{1} << 25) / d));  // as in ExactGram
  std::vector<double> buf(static_cast<size_t>(bh * d));
  std::vector<double> cov(static_cast<size_t>(d * d), 0.0);
  auto rows_to_double = [&](int64_t i0, int64_t h) {
    ForChunks(h * d, int64_t{1} << 18, threads, [&](int64_t, int64_t b, int64_t e) {
      for (int64_t t = b; t < e; ++t) buf[t] = x[i0 * d + t];
    });
  };
  for (int64_t i0 = 0; i0 < n; i0 += bh) {
    const int64_t h = std::min(bh, n - i0);
    rows_to_double(i0, h);
    DetSyrkUpper(false, d, h, buf.data(), d, cov.data(), d, threads);
  }
  timer.Done("covariance matrix");
  std::vector<double> lambda;
  Svd r;
  TopEigen(cov, d, k, lambda, r.vt);
  cov = {};
  timer.Done("eigendecomposition");
  r.s.resize(static_cast<size_t>(k));
  for (int64_t c = 0; c < k; ++c) r.s[c] = std::sqrt(std::max(lambda[c], 0.0));
  CheckRank(r.s, n, d);
  FlipTracker flip(k);
  std::vector<double> ub(static_cast<size_t>(bh * k));
  for (int64_t i0 = 0; i0 < n; i0 += bh) {
    const int64_t h = std::min(bh, n - i0);
    rows_to_double(i0, h);
    DetGemm(CblasTrans, CblasNoTrans, h, k, d, 1.0, buf.data(), d, r.vt.data(), d, 0.0, ub.data(), h, threads, 128);
    flip.Update(ub.data(), h, h);
  }
  r.sign = flip.sign;
  timer.Done("signs");
  return r;
}

// Randomized subspace iteration (Halko, Martinsson & Tropp 2011, Alg. 4.4 + 5.1).
Svd Randomized(const float* x, int64_t n, int64_t d, int64_t k, int64_t l, int q, uint64_t seed, int threads,
               StageTimer& timer) {
  const int di = ToInt(d, "n_features"), li = ToInt(l, "n_components + oversamples");
  // Gaussian test matrix Omega (d x l column-major): column c from its own stream -> thread-count independent.
  std::vector<float> z(static_cast<size_t>(d * l));
  ParallelFor(static_cast<size_t>(l), threads, [&](size_t c, int) {
    GaussianStream g(DeriveSeed(seed, c));
    float* col = z.data() + static_cast<int64_t>(c) * d;
    for (int64_t r = 0; r < d; ++r) col[r] = static_cast<float>(g.Next());
  });
  timer.Done("test matrix");
  std::vector<float> y(static_cast<size_t>(n * l));
  std::vector<double> q64;
  // Y = X Omega (n x l); X is row-major n x d = column-major d x n, hence Trans.
  DetGemm(CblasTrans, CblasNoTrans, n, l, d, 1.0f, x, d, z.data(), d, 0.0f, y.data(), n, threads);
  OrthonormalizeColumns(y.data(), n, l, q64, threads);
  timer.Done("range pass 0");
  for (int it = 1; it <= q; ++it) {
    DetGemm(CblasNoTrans, CblasNoTrans, d, l, n, 1.0f, x, d, y.data(), n, 0.0f, z.data(), d, threads);
    OrthonormalizeColumns(z.data(), d, l, q64, threads);
    DetGemm(CblasTrans, CblasNoTrans, n, l, d, 1.0f, x, d, z.data(), d, 0.0f, y.data(), n, threads);
    OrthonormalizeColumns(y.data(), n, l, q64, threads);
    timer.Done(fmt::format("power iteration {}", it));
  }
  // q64 now holds Q (n x l) in float64, y its float rounding. B^T = X^T Q (d x l).
  DetGemm(CblasNoTrans, CblasNoTrans, d, l, n, 1.0f, x, d, y.data(), n, 0.0f, z.data(), d, threads);
  y = {};
  std::vector<double> bt(z.begin(), z.end());
  z = {};
  timer.Done("projection B = Q^T X");
  // B^T = Qb R  =>  B = R^T Qb^T;  R^T = Ur S Vr^T  =>  B = Ur S (Qb Vr)^T.
  std::vector<double> tau(static_cast<size_t>(l));
  int info = 0, lwork = -1;
  double query = 0, query2 = 0;
  dgeqrf_(&di, &li, bt.data(), &di, tau.data(), &query, &lwork, &info);
  dorgqr_(&di, &li, &li, bt.data(), &di, tau.data(), &query2, &lwork, &info);
  lwork = static_cast<int>(std::max(query, query2)) + 1;
  std::vector<double> work(static_cast<size_t>(lwork));
  dgeqrf_(&di, &li, bt.data(), &di, tau.data(), work.data(), &lwork, &info);
  if (info != 0) Throw("PCA: LAPACK dgeqrf failed on B^T ({} x {}, info = {})", d, l, info);
  std::vector<double> rt(static_cast<size_t>(l * l), 0.0);  // R^T, column-major
  for (int64_t j = 0; j < l; ++j)
    for (int64_t i = 0; i <= j; ++i) rt[i * l + j] = bt[j * d + i];
  dorgqr_(&di, &li, &li, bt.data(), &di, tau.data(), work.data(), &lwork, &info);
  if (info != 0) Throw("PCA: LAPACK dorgqr failed on B^T ({} x {}, info = {})", d, l, info);
  std::vector<double> s(static_cast<size_t>(l)), ur(static_cast<size_t>(l * l)), vrt(static_cast<size_t>(l * l));
  std::vector<int> iwork(static_cast<size_t>(8 * l));
  lwork = -1;
  dgesdd_("S", &li, &li, rt.data(), &li, s.data(), ur.data(), &li, vrt.data(), &li, &query, &lwork, iwork.data(),
          &info, 1);
  lwork = static_cast<int>(query) + 1;
  work.assign(static_cast<size_t>(lwork), 0.0);
  dgesdd_("S", &li, &li, rt.data(), &li, s.data(), ur.data(), &li, vrt.data(), &li, work.data(), &lwork,
          iwork.data(), &info, 1);
  if (info != 0) Throw("PCA: LAPACK dgesdd failed on the {} x {} core matrix (info = {})", l, l, info);
  Svd r;
  r.s.assign(s.begin(), s.begin() + k);
  CheckRank(r.s, n, d);
  // Components (d x k column-major) = Qb (d x l) * first k columns of Vr = (first k rows of Vr^T)^T.
  r.vt.assign(static_cast<size_t>(d * k), 0.0);
  DetGemm(CblasNoTrans, CblasTrans, d, k, l, 1.0, bt.data(), d, vrt.data(), l, 0.0, r.vt.data(), d, threads);
  bt = {};
  timer.Done("small SVD and components");
  // U = Q Ur[:, :k], streamed by row blocks for the svd_flip signs.
  FlipTracker flip(k);
  const int64_t bh = 4096;
  std::vector<double> ub(static_cast<size_t>(std::min(bh, n) * k));
  for (int64_t i0 = 0; i0 < n; i0 += bh) {
    const int64_t h = std::min(bh, n - i0);
    DetGemm(CblasNoTrans, CblasNoTrans, h, k, l, 1.0, q64.data() + i0, n, ur.data(), l, 0.0, ub.data(), h, threads,
            512);
    flip.Update(ub.data(), h, h);
  }
  r.sign = flip.sign;
  timer.Done("signs");
  return r;
}

}  // namespace pca_internal

using namespace pca_internal;

// ---------------------------------------------------------------------------------------------------------
// PcaModel

PcaModel PcaModel::FromSklearn(const SklearnPca& p) {
  PcaModel m;
  m.n_components = p.n_components;
  m.dim = p.n_features;
  m.n_samples = p.n_samples;
  m.whiten = p.whiten;
  m.mean = p.mean;
  m.components = p.components;
  m.explained_variance = p.explained_variance;
  m.explained_variance_ratio = p.explained_variance_ratio;
  m.singular_values = p.singular_values;
  m.noise_variance = p.noise_variance;
  m.solver = "sklearn-" + p.svd_solver;
  m.seed = 0;
  m.Check();
  return m;
}

SklearnPca PcaModel::ToSklearn() const {
  Check();
  SklearnPca p;
  p.n_components = n_components;
  p.n_features = dim;
  p.n_samples = n_samples;
  p.whiten = whiten;
  p.mean = mean;
  p.components = components;
  p.explained_variance = explained_variance;
  p.explained_variance_ratio = explained_variance_ratio;
  p.singular_values = singular_values;
  p.noise_variance = noise_variance;
  if (solver.rfind("sklearn-", 0) == 0)
    p.svd_solver = solver.substr(8);
  else if (solver == "randomized" || solver == "block-krylov")
    p.svd_solver = "randomized";
  else
    p.svd_solver = "full";  // an exact decomposition
  p.dtype = "float32";
  return p;
}

void PcaModel::Check() const {
  if (n_components < 1) Throw("PCA model: n_components = {}, expected >= 1", n_components);
  if (dim < 1) Throw("PCA model: dim (n_features) = {}, expected >= 1", dim);
  if (n_components > dim) Throw("PCA model: n_components = {} exceeds dim = {}", n_components, dim);
  CheckSize(mean, "mean_", dim, "dim", false);
  CheckSize(components, "components_", n_components * dim, "n_components * dim", false);
  CheckSize(explained_variance, "explained_variance_", n_components, "n_components", false);
  CheckSize(explained_variance_ratio, "explained_variance_ratio_", n_components, "n_components", true);
  CheckSize(singular_values, "singular_values_", n_components, "n_components", true);
  CheckFinite(mean, "mean_", 0);
  CheckFinite(components, "components_", dim);
  CheckFinite(explained_variance, "explained_variance_", 0);
  CheckFinite(explained_variance_ratio, "explained_variance_ratio_", 0);
  CheckFinite(singular_values, "singular_values_", 0);
  if (whiten) {
    for (int64_t c = 0; c < n_components; ++c)
      if (!(explained_variance[c] > 0))
        Throw("PCA model: explained_variance_[{}] = {} but whitening divides by its square root (expected > 0)", c,
              explained_variance[c]);
  }
}

// ---------------------------------------------------------------------------------------------------------
// Transform

PcaProjector::PcaProjector(const PcaModel& model, PcaPrecision precision, int threads)
    : model_(&model), precision_(precision), threads_(ResolveThreads(threads)) {
  model.Check();
  const int64_t k = model.n_components;
  if (precision == PcaPrecision::kFloat64) {
    components64_.assign(model.components.begin(), model.components.end());
    scale64_.resize(static_cast<size_t>(k));
    // The reference divides by np.sqrt(explained_variance_): a float32 sqrt, promoted in the division.
    for (int64_t c = 0; c < k; ++c) scale64_[c] = model.whiten ? double{std::sqrt(model.explained_variance[c])} : 1.0;
  } else {
    scale32_.resize(static_cast<size_t>(k));
    for (int64_t c = 0; c < k; ++c) scale32_[c] = model.whiten ? std::sqrt(model.explained_variance[c]) : 1.0f;
  }
}

template <typename T>
void PcaProjector::ApplyImpl(const T* x, int64_t n, float* out, bool l2_normalize) const {
  if (n < 0) Throw("PcaTransform: n = {} rows", n);
  if (n == 0) return;
  if (!x || !out) Throw("PcaTransform: null input or output buffer for {} rows", n);
  const PcaModel& m = *model_;
  const int64_t d = m.dim, k = m.n_components;
  // Fixed row blocks, one single-threaded GEMM each, bound the temporary memory and make the output
  // independent of the thread count (see DetGemm).
  const int64_t bh = 256;
  ScopedBlasThreads blas(1);
  ForChunks(n, bh, threads_, [&](int64_t, int64_t i0, int64_t i1) {
    const int64_t h = i1 - i0;
    if (precision_ == PcaPrecision::kFloat64) {
      std::vector<double> centred(static_cast<size_t>(h * d)), y(static_cast<size_t>(h * k));
      for (int64_t i = 0; i < h; ++i) {
        const T* xi = x + (i0 + i) * d;
        double* ci = centred.data() + i * d;
        for (int64_t j = 0; j < d; ++j) ci[j] = static_cast<double>(xi[j]) - static_cast<double>(m.mean[j]);
      }
      // Row-major y (h x k) = centred (h x d) C^T, i.e. column-major y^T (k x h) = C (k x d) centred^T.
      Gemm(CblasTrans, CblasNoTrans, k, h, d, 1.0, components64_.data(), d, centred.data(), d, 0.0, y.data(), k);
      for (int64_t i = 0; i < h; ++i) {
        double* yi = y.data() + i * k;
        for (int64_t c = 0; c < k; ++c) yi[c] /= scale64_[c];
        if (l2_normalize) {
          double ss = 0;
          for (int64_t c = 0; c < k; ++c) ss += yi[c] * yi[c];
          const double norm = std::sqrt(ss);
          if (norm > 0)
            for (int64_t c = 0; c < k; ++c) yi[c] /= norm;
        }
        float* oi = out + (i0 + i) * k;
        for (int64_t c = 0; c < k; ++c) oi[c] = static_cast<float>(yi[c]);
      }
      return;
    }
    std::vector<float> centred(static_cast<size_t>(h * d));
    for (int64_t i = 0; i < h; ++i) {
      const T* xi = x + (i0 + i) * d;
      float* ci = centred.data() + i * d;
      // float input: float32 subtraction (sklearn on float32 data); double input: rounded once to float32.
      for (int64_t j = 0; j < d; ++j) ci[j] = static_cast<float>(xi[j] - static_cast<T>(m.mean[j]));
    }
    float* y = out + i0 * k;
    Gemm(CblasTrans, CblasNoTrans, k, h, d, 1.0f, m.components.data(), d, centred.data(), d, 0.0f, y, k);
    for (int64_t i = 0; i < h; ++i) {
      float* yi = y + i * k;
      for (int64_t c = 0; c < k; ++c) yi[c] /= scale32_[c];
      if (l2_normalize) {
        double ss = 0;
        for (int64_t c = 0; c < k; ++c) ss += double{yi[c]} * yi[c];
        const float norm = static_cast<float>(std::sqrt(ss));
        if (norm > 0)
          for (int64_t c = 0; c < k; ++c) yi[c] /= norm;
      }
    }
  });
}

void PcaProjector::Apply(const double* x, int64_t n, float* out, bool l2_normalize) const {
  ApplyImpl(x, n, out, l2_normalize);
}
void PcaProjector::Apply(const float* x, int64_t n, float* out, bool l2_normalize) const {
  ApplyImpl(x, n, out, l2_normalize);
}

void PcaTransform(const PcaModel& m, const double* x, int64_t n, float* out, PcaPrecision p, bool l2_normalize) {
  PcaProjector(m, p).Apply(x, n, out, l2_normalize);
}
void PcaTransform(const PcaModel& m, const float* x, int64_t n, float* out, PcaPrecision p, bool l2_normalize) {
  PcaProjector(m, p).Apply(x, n, out, l2_normalize);
}

// ---------------------------------------------------------------------------------------------------------
// Fit

void PcaFitOptions::Check() const {
  if (n_components < 1) ThrowConfig("pca.n_components = {}: expected >= 1", n_components);
  if (power_iterations < 0 || power_iterations > 100)
    ThrowConfig("pca.power_iterations = {}: expected 0..100", power_iterations);
  if (oversamples < -1) ThrowConfig("pca.oversamples = {}: expected >= 0, or -1 for auto", oversamples);
  if (threads < 0) ThrowConfig("pca.threads = {}: expected >= 0 (0 = default)", threads);
  if (krylov_depth < 1 || krylov_depth > 50) ThrowConfig("pca.krylov_depth = {}: expected 1..50", krylov_depth);
  if (krylov_start_iterations < 0 || krylov_start_iterations > 50)
    ThrowConfig("pca.krylov_start_iterations = {}: expected 0..50", krylov_start_iterations);
  if (exact_max_dim < 0 || exact_max_dim > kExactHardLimit)
    ThrowConfig("pca.exact_max_dim = {}: expected 0..{}", exact_max_dim, kExactHardLimit);
}

PcaSolver ResolvePcaSolver(const PcaFitOptions& o, int64_t n, int64_t d) {
  const bool exact = o.solver == PcaSolver::kExact || o.solver == PcaSolver::kExactGram ||
                     o.solver == PcaSolver::kExactCovariance ||
                     (o.solver == PcaSolver::kAuto && std::min(n, d) <= o.exact_max_dim);
  if (exact)
    return o.solver == PcaSolver::kExactGram || (o.solver != PcaSolver::kExactCovariance && n <= d)
               ? PcaSolver::kExactGram
               : PcaSolver::kExactCovariance;
  return o.solver == PcaSolver::kRandomized ? PcaSolver::kRandomized : PcaSolver::kBlockKrylov;
}

int64_t RequestedOversamples(const PcaFitOptions& o, PcaSolver resolved) {
  if (o.oversamples >= 0) return o.oversamples;
  return resolved == PcaSolver::kRandomized ? std::max<int64_t>(10, o.n_components) : 10;
}

PcaModel FitPca(float* X, int64_t n, int64_t d, const PcaFitOptions& o, PcaFitReport* report) {
  o.Check();
  if (!X) Throw("FitPca: null data buffer");
  if (n < 2) ThrowInput("FitPca: {} samples given, at least 2 are needed (variances divide by n - 1)", n);
  if (d < 1) ThrowInput("FitPca: {} features given, expected >= 1", d);
  const int64_t k = o.n_components, mn = std::min(n, d);
  if (k > mn)
    ThrowConfig("pca.n_components = {} exceeds min(n_samples, n_features) = min({}, {}) = {}", k, n, d, mn);
  const PcaSolver solver = ResolvePcaSolver(o, n, d);
  const bool gram = solver == PcaSolver::kExactGram, exact = gram || solver == PcaSolver::kExactCovariance;
  const int64_t exact_dim = gram ? n : d;
  if (exact && exact_dim > kExactHardLimit)
    ThrowConfig("pca.solver = '{}' needs a float64 {} x {} {} matrix (n_samples = {}, n_features = {}); the limit is "
                "{}: use 'block-krylov' or 'randomized'",
                EnumName(o.solver), exact_dim, exact_dim, gram ? "Gram" : "covariance", n, d, kExactHardLimit);
  const bool randomized = solver == PcaSolver::kRandomized;
  const int threads = ResolveThreads(o.threads);
  // BLAS and LAPACK run single-threaded; parallelism comes from our fixed partitions (DetGemm, ForChunks), so
  // the model is bitwise the same at any thread count.
  ScopedBlasThreads blas(1);
  PcaFitReport local;
  PcaFitReport& rep = report ? *report : local;
  rep = PcaFitReport{};
  // Stages: centring, then 3 (exact), power_iterations + 5 (randomized) or krylov_start_iterations +
  // krylov_depth + 6 (block Krylov; fewer when the Krylov space is exhausted early), then the model.
  Progress progress(fmt::format("PCA fit {} x {} -> {} (stages)", n, d, k),
                    static_cast<size_t>(exact        ? 5
                                        : randomized ? o.power_iterations + 7
                                                     : o.krylov_start_iterations + o.krylov_depth + 8));
  StageTimer timer(&rep, &progress);

  // Column means in double (sklearn's mean_ is their float32 rounding); also rejects non-finite input.
  std::vector<float> mean(static_cast<size_t>(d));
  ForChunks(d, 512, threads, [&](int64_t, int64_t j0, int64_t j1) {
    std::vector<double> s(static_cast<size_t>(j1 - j0), 0.0);
    for (int64_t i = 0; i < n; ++i) {
      const float* row = X + i * d;
      for (int64_t j = j0; j < j1; ++j) s[j - j0] += row[j];
    }
    for (int64_t j = j0; j < j1; ++j) {
      if (!std::isfinite(s[j - j0])) {
        for (int64_t i = 0; i < n; ++i)
          if (!std::isfinite(X[i * d + j])) ThrowInput("FitPca: sample {} feature {} is {}", i, j, X[i * d + j]);
      }
      mean[j] = static_cast<float>(s[j - j0] / static_cast<double>(n));
    }
  });
  // Centre in float32 as sklearn does (X -= mean_), and accumulate the total sum of squares in double.
  const int64_t row_chunk = 64;
  std::vector<double> partial(static_cast<size_t>((n + row_chunk - 1) / row_chunk), 0.0);
  ForChunks(n, row_chunk, threads, [&](int64_t c, int64_t i0, int64_t i1) {
    double ss = 0;
    for (int64_t i = i0; i < i1; ++i) {
      float* row = X + i * d;
      for (int64_t j = 0; j < d; ++j) {
        row[j] -= mean[j];
        ss += double{row[j]} * row[j];
      }
    }
    partial[c] = ss;
  });
  double total_ss = 0;
  for (double p : partial) total_ss += p;  // fixed order
  const double total_var = total_ss / static_cast<double>(n - 1);
  rep.total_variance = total_var;
  timer.Done("mean and centring");

  Svd svd;
  if (exact) {
    rep.solver = gram ? "exact-gram" : "exact-covariance";
    svd = gram ? ExactGram(X, n, d, k, threads, timer) : ExactCovariance(X, n, d, k, threads, timer);
  } else if (randomized) {
    const int64_t p = std::min(RequestedOversamples(o, solver), mn - k);
    rep.solver = "randomized";
    rep.oversamples = p;
    rep.power_iterations = o.power_iterations;
    svd = Randomized(X, n, d, k, k + p, o.power_iterations, o.seed, threads, timer);
  } else {
    // Block b = k + p, depth q, clamped so that the (q + 1) b dimensional basis fits in min(n, d): the
    // oversampling is cut first (depth matters more for accuracy), then the depth.
    int64_t p = std::min(RequestedOversamples(o, solver), mn - k);
    if ((o.krylov_depth + 1) * (k + p) > mn) p = std::max<int64_t>(0, mn / (o.krylov_depth + 1) - k);
    const int q = static_cast<int>(std::min<int64_t>(o.krylov_depth, mn / (k + p) - 1));
    rep.solver = "block-krylov";
    rep.oversamples = p;
    rep.power_iterations = q;
    svd = BlockKrylov(X, n, d, k, k + p, q, o.krylov_start_iterations, o.seed, threads, timer);
    rep.basis_dim = svd.basis_dim;
  }

  PcaModel m;
  m.n_components = k;
  m.dim = d;
  m.n_samples = n;
  m.whiten = o.whiten;
  m.mean = std::move(mean);
  m.components.resize(static_cast<size_t>(k * d));
  m.singular_values.resize(static_cast<size_t>(k));
  m.explained_variance.resize(static_cast<size_t>(k));
  m.explained_variance_ratio.resize(static_cast<size_t>(k));
  double ev_sum = 0;
  for (int64_t c = 0; c < k; ++c) {
    const float sign = static_cast<float>(svd.sign[c]);
    const double* src = svd.vt.data() + c * d;
    float* dst = m.components.data() + c * d;
    for (int64_t j = 0; j < d; ++j) dst[j] = sign * static_cast<float>(src[j]);
    const double ev = svd.s[c] * svd.s[c] / static_cast<double>(n - 1);
    m.singular_values[c] = static_cast<float>(svd.s[c]);
    m.explained_variance[c] = static_cast<float>(ev);
    m.explained_variance_ratio[c] = static_cast<float>(ev / total_var);
    ev_sum += ev;
  }
  m.noise_variance = k < mn ? (total_var - ev_sum) / static_cast<double>(mn - k) : 0.0;
  m.solver = rep.solver;
  m.seed = exact ? 0 : o.seed;
  timer.Done("model");
  m.Check();
  return m;
}

// ---------------------------------------------------------------------------------------------------------
// Random numbers

double GaussianStream::Next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Box-Muller on two 53-bit uniforms; u1 in (0, 1] keeps the logarithm finite.
  const double u1 = static_cast<double>((engine_() >> 11) + 1) * 0x1p-53;
  const double u2 = static_cast<double>(engine_() >> 11) * 0x1p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double t = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(t);
  has_spare_ = true;
  return r * std::cos(t);
}

uint64_t DeriveSeed(uint64_t seed, uint64_t index) {
  uint64_t z = seed + (index + 1) * 0x9E3779B97F4A7C15ull;  // SplitMix64
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace vpr
