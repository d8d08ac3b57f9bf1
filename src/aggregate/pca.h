// Principal component analysis of SegVLAD descriptors (SPEC 1.4, SPEC 2 step 7): the fitted model in
// scikit-learn's conventions, the whitened transform, and a fit that works at the paper's scale
// (50,000 SuperSegment VLADs x 49,152 dimensions) without ever forming a d x d matrix.
//
// Threads: every product runs as single-threaded BLAS calls on fixed blocks spread over our own workers
// (OpenBLAS' own threading changes results with the thread count), so fits and transforms are bitwise the
// same at any thread count. OpenBLAS' process-wide thread count is set to 1 during these calls and restored.
//
// Conventions (identical to sklearn 1.2 PCA, so a model fitted here and one loaded from the reference's
// pickle are interchangeable):
//  * mean_[j]  = float32 of the column mean (the sum is accumulated in double; numpy sums float32 rows in
//    float32, so mean_ differs from sklearn's by ~1e-8 on the fixture);
//  * the data are centred in float32 (X -= mean_), as sklearn does in place;
//  * singular_values_ = S of the centred data, explained_variance_ = S^2 / (n - 1);
//  * explained_variance_ratio_ = explained_variance_ / total variance, total variance = sum over columns of
//    the ddof=1 column variances of the centred data;
//  * noise_variance_ = (total variance - sum(explained_variance_)) / (min(n, d) - n_components), 0 when
//    n_components = min(n, d);
//  * SIGN CONVENTION (sklearn's svd_flip with u_based_decision=True): for every component c, let
//    u_c = Xc v_c / S_c be its left singular vector (one entry per fitted sample); the sample i with the
//    largest |u_c[i]| (the first such i on exact ties) has u_c[i] > 0. The sign is therefore a property of
//    the fitted samples and their order, not of the component alone. Signs never change distances.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "io/sklearn_pca.h"

#include "util/enum.h"

namespace vpr {

struct PcaModel {
  int64_t n_components = 0, dim = 0, n_samples = 0;
  bool whiten = true;
  std::vector<float> mean;                      // [dim]
  std::vector<float> components;                // [n_components, dim], row-major, orthonormal rows
  std::vector<float> explained_variance;        // [n_components], descending
  std::vector<float> explained_variance_ratio;  // [n_components] (may be empty for imported models)
  std::vector<float> singular_values;           // [n_components] (may be empty for imported models)
  double noise_variance = 0.0;
  // How the model was obtained, recorded in results: "exact-gram", "exact-covariance", "randomized", "block-krylov"
  // (FitPca) or "sklearn-<svd_solver>" (FromSklearn); seed of the randomized solver (0 otherwise).
  std::string solver;
  uint64_t seed = 0;

  static PcaModel FromSklearn(const SklearnPca& p);
  SklearnPca ToSklearn() const;
  // Shapes, finite values and (when whitening) positive variances; throws vpr::Error naming the field,
  // the index and the expected / actual value.
  void Check() const;
};

enum class PcaPrecision {
  kFloat32,  // centring in float32 (or rounded once to float32), sgemm, float32 whitening
  kFloat64,  // the reference's arithmetic: float64 (x - mean_) @ components_.T / sqrt(ev), float64 L2 norm
};
template <>
struct EnumNames<PcaPrecision> {
  static constexpr std::pair<PcaPrecision, std::string_view> kNames[] = {{PcaPrecision::kFloat32, "float32"},
                                                                         {PcaPrecision::kFloat64, "float64"}};
};

// PcaFitOptions::solver (see there).
enum class PcaSolver { kAuto, kExact, kExactGram, kExactCovariance, kRandomized, kBlockKrylov };
template <>
struct EnumNames<PcaSolver> {
  static constexpr std::pair<PcaSolver, std::string_view> kNames[] = {{PcaSolver::kAuto, "auto"},
                                                                      {PcaSolver::kExact, "exact"},
                                                                      {PcaSolver::kExactGram, "exact-gram"},
                                                                      {PcaSolver::kExactCovariance, "exact-covariance"},
                                                                      {PcaSolver::kRandomized, "randomized"},
                                                                      {PcaSolver::kBlockKrylov, "block-krylov"}};
};

// The transform of SPEC 1.4 followed (optionally) by the row L2 normalisation of the reference's
// normalizeFeat: out[i] = y_i / |y_i| with y_i = (x_i - mean_) @ components_.T [/ sqrt(explained_variance_)].
// kFloat64 reproduces the reference up to BLAS rounding: x and mean_ promoted to float64, float64 GEMM,
// division by (double)sqrtf(explained_variance_), float64 norm, one final rounding to float32 (what faiss
// receives). A row whose projection is exactly zero stays zero (the reference would divide 0 by 0).
// The projector keeps a pointer to the model (which must outlive it) and, for kFloat64, a float64 copy of
// the components (n_components * dim * 8 bytes) so that repeated calls do not convert them again.
class PcaProjector {
 public:
  // threads: BLAS threads during Apply (0 = ResolveThreads default).
  PcaProjector(const PcaModel& model, PcaPrecision precision, int threads = 0);
  int64_t dim() const { return model_->dim; }
  int64_t out_dim() const { return model_->n_components; }
  PcaPrecision precision() const { return precision_; }
  // x: [n, dim] row-major; out: [n, n_components] row-major. Results do not depend on the thread count.
  void Apply(const double* x, int64_t n, float* out, bool l2_normalize) const;
  void Apply(const float* x, int64_t n, float* out, bool l2_normalize) const;

 private:
  template <typename T>
  void ApplyImpl(const T* x, int64_t n, float* out, bool l2_normalize) const;
  const PcaModel* model_;
  PcaPrecision precision_;
  int threads_;
  std::vector<double> components64_;  // kFloat64 only
  std::vector<double> scale64_;       // 1 / (double)sqrtf(ev) or 1 (kFloat64)
  std::vector<float> scale32_;        // 1 / sqrtf(ev) or 1 (kFloat32)
};

// One-shot forms of PcaProjector::Apply.
void PcaTransform(const PcaModel& m, const double* x, int64_t n, float* out, PcaPrecision p, bool l2_normalize);
void PcaTransform(const PcaModel& m, const float* x, int64_t n, float* out, PcaPrecision p, bool l2_normalize);

struct PcaFitOptions {
  int64_t n_components = 1024;
  bool whiten = true;
  // auto: exact when min(n, d) <= exact_max_dim, else block-krylov.
  // exact: eigendecomposition (LAPACK dsyevr, float64) of the Gram matrix Xc Xc^T (n <= d) or of the
  //   covariance Xc^T Xc (d < n), whichever is smaller; refused above kExactHardLimit. exact-gram and
  //   exact-covariance force one of the two.
  // randomized: subspace iteration (Halko, Martinsson & Tropp 2011, Alg. 4.4) with a seeded Gaussian test
  //   matrix of n_components + oversamples columns, `power_iterations` passes of X^T then X, each followed by
  //   a float64 Householder QR; products in float32 sgemm on the caller's buffer.
  // block-krylov: randomized block Krylov (Musco & Musco 2015) with blocks of b = n_components + oversamples
  //   columns (auto oversamples: 10): a seeded Gaussian start block X W refined by `krylov_start_iterations`
  //   subspace iterations s, then `krylov_depth` applications q of X X^T, Rayleigh-Ritz (float64) on the
  //   span of [Y, (X X^T) Y, ..., (X X^T)^q Y], Y = (X X^T)^s X W. The float32 basis is orthonormalised block by
  //   block (Gram-Schmidt twice, rank-revealing SVQB); directions of a new block that lie numerically inside
  //   the basis are dropped (deflation), so rank-deficient data and exhausted Krylov spaces stay exact. It
  //   reads X 2 (s + q + 1) b columns' worth (randomized: 2 (q + 1) (k + p)), holds the float32 basis
  //   (n x (q+1) b) and B^T = X^T Q (d x (q+1) b) and nothing else of that size. Defaults (s = 3, q = 3,
  //   p = 10) on a full-rank spectrum with eigenvalues ~ 1/j (n = 8000, d = 8192, k = 512, S_2k / S_k = 0.71):
  //   every explained variance within 5.7e-6 relative and every component within 1 - |cos| = 1.7e-6 of the
  //   truth, in a third of randomized's flops (s = 0: 4e-3 and 0.22, hence s). See bench/pca_fit_bench.cc
  //   and src/aggregate/pca_krylov.cc.
  PcaSolver solver = PcaSolver::kAuto;
  // Subspace-iteration passes and oversampling. The eigenvalues of the trailing components converge like
  // (S_{k+p+1} / S_k)^(4q+2) (measured on the fixture); VLAD spectra decay slowly (fixture order 0:
  // S_64 / S_32 = 0.81), so the defaults are generous: l = k + p = 2k columns (about the cost optimum) and
  // q = 10, which reaches 1e-4 relative accuracy for S_2k / S_k down to 0.8. See bench/pca_fit_bench.cc.
  int power_iterations = 10;
  int64_t oversamples = -1;  // -1 = auto: max(10, n_components), clamped to min(n, d) - n_components
  // Block Krylov depth q and start iterations s (block-krylov only; not config keys yet). q is clamped so that
  // (q + 1) b <= min(n, d); the basis' memory grows with q, the cost of a fit with s + q (see block-krylov).
  int krylov_depth = 3;
  int krylov_start_iterations = 3;
  uint64_t seed = 42;        // randomized solvers only
  int threads = 0;           // 0 = ResolveThreads default; BLAS and our own loops
  int64_t exact_max_dim = 8000;
  void Check() const;  // throws ConfigError naming the key and the value
  bool operator==(const PcaFitOptions&) const = default;
};

// Largest min(n, d) the exact solver accepts (its float64 min(n,d)^2 matrix is 3.2 GB here).
inline constexpr int64_t kExactHardLimit = 20000;

// What a fit did, for logs and benchmarks.
struct PcaFitReport {
  std::string solver;  // resolved solver: exact-gram | exact-covariance | randomized | block-krylov
  int64_t oversamples = 0;
  int power_iterations = 0;  // block-krylov: the depth q
  int64_t basis_dim = 0;     // block-krylov: dimension of the Krylov basis after deflation (<= (q + 1) b)
  double total_variance = 0.0;
  std::vector<std::pair<std::string, double>> stage_seconds;  // in execution order
};

// The solver FitPca uses on n x d data: kExactGram (n <= d) or kExactCovariance for the exact solvers and for
// auto when min(n, d) <= exact_max_dim, kBlockKrylov for auto above it, kRandomized or kBlockKrylov as asked.
// The one place that resolves `auto` (the memory estimate asks it too).
PcaSolver ResolvePcaSolver(const PcaFitOptions& o, int64_t n, int64_t d);
// Oversamples p a solver asks for before FitPca clamps them to the data: o.oversamples, or its auto value
// (randomized: max(10, k); block-krylov: 10).
int64_t RequestedOversamples(const PcaFitOptions& o, PcaSolver resolved);

// X: n x d row-major float32 (float32 is what the reference fits on). X is CENTRED IN PLACE (X -= mean_):
// reusing the caller's buffer is what lets 50,000 x 49,152 (9.8 GB) fit in 24 GB. Throws InputError for
// non-finite values (naming row and column), Error when the centred data have fewer than n_components
// non-zero singular values (whitening would divide by zero).
PcaModel FitPca(float* X, int64_t n, int64_t d, const PcaFitOptions& o, PcaFitReport* report = nullptr);

// Gaussian N(0, 1) stream used for the randomized solver's test matrix: std::mt19937_64 with a Box-Muller
// transform of our own, so that a seed gives the same numbers with every standard library (up to the last
// bit of libm's log/sin/cos). Exposed for the benchmark's synthetic data and for tests.
class GaussianStream {
 public:
  explicit GaussianStream(uint64_t seed) : engine_(seed) {}
  double Next();

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Seed of an independent stream number `index` derived from `seed` (SplitMix64 mixing), so that blocks of
// random numbers can be generated in parallel and still not depend on the thread count.
uint64_t DeriveSeed(uint64_t seed, uint64_t index);

}  // namespace vpr
