// PCA fit at the paper's scale (SPEC 1.4: 50,000 SuperSegment VLADs x 49,152 dims -> 1024 whitened
// components) on synthetic data whose exact answer is known, plus the float32-vs-float64 transform gap.
//
// Data: X = 1 mu^T + U diag(s) V^T, float32, n x d, with s_j = c (j+1)^-decay for j < rank, U (n x rank)
// and V (d x rank) exactly orthonormal and U's columns summing to zero, so the centred data have singular
// values s and right singular vectors V (up to float32 rounding of X): explained_variance_ must be
// s_j^2 / (n - 1) and component j must be +-V[:, j]. V is a DCT-II basis (non-constant vectors) with a
// seeded random row permutation and column signs; U = (non-constant DCT-II basis) R with R a seeded random
// rank x rank orthogonal matrix, so U is exactly orthonormal and centred without a QR of an n x rank matrix,
// and its rows are generic (a bare DCT basis has exact |u| ties, which would make svd_flip's signs arbitrary).
// c is set so that centred rows have a mean squared norm of 0.75 and |mu| = 0.5 (rows of norm ~1, like VLAD
// descriptors).
// Nothing d x d is ever formed. Not a test: it prints figures, nothing asserts on time.
#include <CLI/CLI.hpp>
#include <cblas.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "aggregate/pca.h"

extern "C" {
void dgeqrf_(const int* m, const int* n, double* a, const int* lda, double* tau, double* work, const int* lwork,
             int* info);
void dorgqr_(const int* m, const int* n, const int* k, double* a, const int* lda, const double* tau, double* work,
             const int* lwork, int* info);
}
#include "util/log.h"
#include "util/memory.h"
#include "util/thread_pool.h"

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double StatusGiB(const char* key) { return vpr::ProcessStatusGiB(key); }
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Resets VmHWM to the current RSS (Linux >= 4.0), so that the fit's own peak can be measured.
bool ResetPeak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  return static_cast<bool>(f);
}

struct Synthetic {
  int64_t n = 0, d = 0, rank = 0;
  std::vector<double> s;     // [rank] singular values of the centred data
  std::vector<float> mu;     // [d]
  std::vector<float> v;      // [d x rank] column-major, orthonormal columns
  std::vector<float> us;     // [n x rank] column-major U diag(s) (freed after generation)
};

// DCT-II vector (c + 1) of size m at position p: sqrt(2/m) cos(pi (c+1) (2p + 1) / 2m) (non-constant: unit norm,
// zero sum).
inline double Dct(int64_t m, int64_t c, int64_t p) {
  return std::sqrt(2.0 / static_cast<double>(m)) *
         std::cos(M_PI * static_cast<double>(c + 1) * static_cast<double>(2 * p + 1) / (2.0 * static_cast<double>(m)));
}

std::vector<int64_t> Permutation(int64_t m, std::mt19937_64& rng) {
  std::vector<int64_t> perm(static_cast<size_t>(m));
  std::iota(perm.begin(), perm.end(), 0);
  for (int64_t i = m - 1; i > 0; --i) std::swap(perm[i], perm[static_cast<int64_t>(rng() % static_cast<uint64_t>(i + 1))]);
  return perm;
}

// V: d x rank column-major float, permuted and sign-flipped DCT columns.
void MakeV(Synthetic& syn, uint64_t seed, int threads) {
  std::mt19937_64 rng(seed);
  const std::vector<int64_t> perm = Permutation(syn.d, rng);
  std::vector<double> sign(static_cast<size_t>(syn.rank));
  for (auto& e : sign) e = (rng() & 1) ? 1.0 : -1.0;
  syn.v.resize(static_cast<size_t>(syn.d * syn.rank));
  vpr::ParallelFor(static_cast<size_t>(syn.rank), threads, [&](size_t c, int) {
    float* col = syn.v.data() + static_cast<int64_t>(c) * syn.d;
    for (int64_t i = 0; i < syn.d; ++i) col[i] = static_cast<float>(sign[c] * Dct(syn.d, static_cast<int64_t>(c), perm[i]));
  });
}

// us = U diag(s), n x rank column-major float, U = DCT R (R orthogonal from the QR of a Gaussian matrix).
void MakeUs(Synthetic& syn, uint64_t seed, int threads) {
  const int r = static_cast<int>(syn.rank);
  std::vector<double> rot(static_cast<size_t>(syn.rank * syn.rank));
  vpr::GaussianStream g(seed);
  for (auto& e : rot) e = g.Next();
  std::vector<double> tau(static_cast<size_t>(r));
  int info = 0, lwork = -1;
  double query = 0;
  dgeqrf_(&r, &r, rot.data(), &r, tau.data(), &query, &lwork, &info);
  lwork = static_cast<int>(query) + 1;
  std::vector<double> work(static_cast<size_t>(lwork));
  openblas_set_num_threads(threads);
  dgeqrf_(&r, &r, rot.data(), &r, tau.data(), work.data(), &lwork, &info);
  dorgqr_(&r, &r, &r, rot.data(), &r, tau.data(), work.data(), &lwork, &info);
  std::mt19937_64 rng(vpr::DeriveSeed(seed, 1));
  const std::vector<int64_t> perm = Permutation(syn.n, rng);
  syn.us.resize(static_cast<size_t>(syn.n * syn.rank));
  const int64_t bh = 1024;
  std::vector<double> block(static_cast<size_t>(bh * syn.rank)), out(block.size());
  for (int64_t i0 = 0; i0 < syn.n; i0 += bh) {
    const int64_t h = std::min(bh, syn.n - i0);
    vpr::ParallelFor(static_cast<size_t>(syn.rank), threads, [&](size_t c, int) {
      for (int64_t i = 0; i < h; ++i) block[c * h + i] = Dct(syn.n, static_cast<int64_t>(c), perm[i0 + i]);
    });
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(h), r, r, 1.0, block.data(),
                static_cast<int>(h), rot.data(), r, 0.0, out.data(), static_cast<int>(h));
    for (int64_t c = 0; c < syn.rank; ++c)
      for (int64_t i = 0; i < h; ++i) syn.us[c * syn.n + i0 + i] = static_cast<float>(syn.s[c] * out[c * h + i]);
  }
}

Synthetic MakeSpectrum(int64_t n, int64_t d, int64_t rank, double decay, uint64_t seed, int threads) {
  Synthetic syn;
  syn.n = n;
  syn.d = d;
  syn.rank = rank;
  syn.s.resize(static_cast<size_t>(rank));
  double ss = 0;
  for (int64_t j = 0; j < rank; ++j) ss += std::pow(static_cast<double>(j + 1), -2 * decay);
  const double c = std::sqrt(0.75 * static_cast<double>(n) / ss);
  for (int64_t j = 0; j < rank; ++j) syn.s[j] = c * std::pow(static_cast<double>(j + 1), -decay);
  MakeV(syn, vpr::DeriveSeed(seed, 1), threads);
  vpr::GaussianStream g(vpr::DeriveSeed(seed, 2));
  syn.mu.resize(static_cast<size_t>(d));
  double mn = 0;
  for (auto& e : syn.mu) {
    e = static_cast<float>(g.Next());
    mn += double{e} * e;
  }
  for (auto& e : syn.mu) e = static_cast<float>(e * 0.5 / std::sqrt(mn));
  return syn;
}

// X (row-major n x d) = mu + U diag(s) V^T, i.e. column-major X^T = V (d x r) (U diag(s))^T.
std::unique_ptr<float[]> Generate(Synthetic& syn, uint64_t seed, int threads) {
  if (syn.us.empty()) MakeUs(syn, vpr::DeriveSeed(seed, 3), threads);
  std::unique_ptr<float[]> x(new float[static_cast<size_t>(syn.n * syn.d)]);
  openblas_set_num_threads(threads);
  cblas_sgemm(CblasColMajor, CblasNoTrans, CblasTrans, static_cast<int>(syn.d), static_cast<int>(syn.n),
              static_cast<int>(syn.rank), 1.0f, syn.v.data(), static_cast<int>(syn.d), syn.us.data(),
              static_cast<int>(syn.n), 0.0f, x.get(), static_cast<int>(syn.d));
  vpr::ParallelFor(static_cast<size_t>(syn.n), threads, [&](size_t i, int) {
    float* row = x.get() + static_cast<int64_t>(i) * syn.d;
    for (int64_t j = 0; j < syn.d; ++j) row[j] += syn.mu[j];
  });
  return x;
}

// Fresh rows from the same distribution: mu + sum_j s_j g_j / sqrt(n) V[:, j].
std::vector<float> FreshRows(const Synthetic& syn, int64_t rows, uint64_t seed) {
  std::vector<float> coef(static_cast<size_t>(rows * syn.rank));
  vpr::GaussianStream g(vpr::DeriveSeed(seed, 4));
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < syn.rank; ++j)
      coef[j * rows + i] = static_cast<float>(syn.s[j] * g.Next() / std::sqrt(static_cast<double>(syn.n)));
  std::vector<float> x(static_cast<size_t>(rows * syn.d));
  cblas_sgemm(CblasColMajor, CblasNoTrans, CblasTrans, static_cast<int>(syn.d), static_cast<int>(rows),
              static_cast<int>(syn.rank), 1.0f, syn.v.data(), static_cast<int>(syn.d), coef.data(),
              static_cast<int>(rows), 0.0f, x.data(), static_cast<int>(syn.d));
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < syn.d; ++j) x[i * syn.d + j] += syn.mu[j];
  return x;
}

// The exact model for a fitted one: same mean, components +-V[:, j] (sign of the fitted one), s_j^2/(n-1).
vpr::PcaModel TrueModel(const Synthetic& syn, const vpr::PcaModel& fitted) {
  vpr::PcaModel t = fitted;
  const int64_t d = syn.d;
  for (int64_t c = 0; c < t.n_components; ++c) {
    const float* v = syn.v.data() + c * d;
    float* dst = t.components.data() + c * d;
    double dot = 0;
    for (int64_t j = 0; j < d; ++j) dot += double{v[j]} * fitted.components[c * d + j];
    const float sign = dot < 0 ? -1.0f : 1.0f;
    for (int64_t j = 0; j < d; ++j) dst[j] = sign * v[j];
    t.explained_variance[c] = static_cast<float>(syn.s[c] * syn.s[c] / static_cast<double>(syn.n - 1));
  }
  return t;
}

double MaxAbsDiff(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(double{a[i]} - double{b[i]}));
  return m;
}

void ReportAccuracy(const Synthetic& syn, const vpr::PcaModel& m) {
  const int64_t k = m.n_components, d = syn.d;
  std::vector<double> rel(static_cast<size_t>(k)), cosv(static_cast<size_t>(k));
  for (int64_t c = 0; c < k; ++c) {
    const double ev = syn.s[c] * syn.s[c] / static_cast<double>(syn.n - 1);
    rel[c] = std::abs(m.explained_variance[c] / ev - 1.0);
    double dot = 0, vv = 0, cc = 0;
    for (int64_t j = 0; j < d; ++j) {
      dot += double{syn.v[c * d + j]} * m.components[c * d + j];
      vv += double{syn.v[c * d + j]} * syn.v[c * d + j];
      cc += double{m.components[c * d + j]} * m.components[c * d + j];
    }
    cosv[c] = std::abs(dot) / std::sqrt(vv * cc);
  }
  int64_t good_ev = 0, good_cos = 0;
  while (good_ev < k && rel[good_ev] < 1e-4) ++good_ev;
  while (good_cos < k && cosv[good_cos] > 0.9999) ++good_cos;
  std::printf("  accuracy vs the known spectrum (%s):\n", m.solver.c_str());
  std::printf("    leading components with explained_variance rel err < 1e-4: %lld of %lld; with |cos| > 0.9999: %lld\n",
              static_cast<long long>(good_ev), static_cast<long long>(k), static_cast<long long>(good_cos));
  std::printf("    component:     ");
  std::vector<int64_t> at;
  for (double f : {0.0, 0.25, 0.5, 0.75, 0.9}) at.push_back(static_cast<int64_t>(f * static_cast<double>(k)));
  at.push_back(k - 1);
  for (int64_t c : at) std::printf(" %10lld", static_cast<long long>(c));
  std::printf("\n    ev rel err:    ");
  for (int64_t c : at) std::printf(" %10.2e", rel[c]);
  std::printf("\n    1 - |cos|:     ");
  for (int64_t c : at) std::printf(" %10.2e", 1 - cosv[c]);
  std::printf("\n    max ev rel err %.3g, max 1-|cos| %.3g\n", *std::max_element(rel.begin(), rel.end()),
              1 - *std::min_element(cosv.begin(), cosv.end()));
}

// sgemm rate of the fit's kernel shape: `threads` workers, each one single-threaded 1024 x 1024 x 8192 sgemm
// (FitPca's DetGemm blocks), repeated for about `seconds`.
double MeasureSgemmGflops(int threads, double seconds) {
  const int m = 1024, nn = 1024, kk = 8192;
  std::vector<std::vector<float>> a(threads), b(threads), c(threads);
  for (int t = 0; t < threads; ++t) {
    a[t].assign(static_cast<size_t>(m) * kk, 0.5f);
    b[t].assign(static_cast<size_t>(kk) * nn, 0.25f);
    c[t].assign(static_cast<size_t>(m) * nn, 0.0f);
  }
  openblas_set_num_threads(1);
  const auto t0 = Clock::now();
  int reps = 0;
  while (reps < 2 || Seconds(t0) < seconds) {
    vpr::ParallelFor(static_cast<size_t>(threads), threads, [&](size_t t, int) {
      cblas_sgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, m, nn, kk, 1.0f, a[t].data(), m, b[t].data(), kk, 0.0f,
                  c[t].data(), m);
    });
    ++reps;
  }
  return 2.0 * m * nn * kk * threads * reps / Seconds(t0) / 1e9;
}

// Floating-point work of a fit stage's products with X (2 n d flops per column), 0 for other stages. Block
// Krylov blocks are counted at the full width b (deflation may leave them narrower).
double StageGflop(const std::string& stage, const vpr::PcaFitReport& rep, int64_t n, int64_t d, int64_t k) {
  const double col = 2.0 * static_cast<double>(n) * static_cast<double>(d) / 1e9;
  const double b = static_cast<double>(k + rep.oversamples);
  if (stage.rfind("power iteration", 0) == 0 || stage.rfind("krylov block ", 0) == 0 ||
      stage.rfind("start iteration", 0) == 0) {
    if (stage == "krylov block 0" || stage == "range pass 0") return col * b;
    return 2 * col * b;
  }
  if (stage == "range pass 0" || stage.rfind("projection", 0) == 0) return col * b;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"PCA fit at scale: randomized (and exact) solvers on synthetic data with a known spectrum"};
  int64_t n = 50000, d = 49152, k = 1024, rank = -1, oversamples = -1, rows = 2000;
  double decay = 0.5;
  int power_iterations = vpr::PcaFitOptions{}.power_iterations, threads = 0;
  uint64_t seed = 1;
  std::string solver = "block-krylov";
  int krylov_depth = vpr::PcaFitOptions{}.krylov_depth;
  double sgemm_seconds = 5;
  app.add_option("--n", n, "samples");
  app.add_option("--d", d, "dimensions");
  app.add_option("--k", k, "components");
  app.add_option("--rank", rank, "rank of the synthetic data (default 4k)");
  app.add_option("--decay", decay, "singular values s_j ~ (j+1)^-decay (0.5: eigenvalues ~ 1/j)");
  app.add_option("--power-iterations", power_iterations, "subspace iterations q");
  app.add_option("--oversamples", oversamples, "oversamples p (-1: solver default)");
  app.add_option("--krylov-depth", krylov_depth, "block Krylov depth q (block-krylov)");
  app.add_option("--sgemm-seconds", sgemm_seconds, "seconds of the sgemm rate measurement before the fit (0: skip)");
  app.add_option("--threads", threads, "threads (0: default)");
  app.add_option("--seed", seed, "seed of the data (the solver uses PcaFitOptions' default seed)");
  app.add_option("--solver", solver,
                 "block-krylov | randomized | exact | both (exact, then block-krylov on the same data, compared) | "
                 "all (exact, randomized, block-krylov)")
      ->check(CLI::IsMember({"block-krylov", "randomized", "exact", "both", "all"}));
  app.add_option("--transform-rows", rows, "fresh rows for the float32-vs-float64 transform comparison");
  CLI11_PARSE(app, argc, argv);
  if (rank < 0) rank = std::min<int64_t>({4 * k, n - 1, d});
  threads = vpr::ResolveThreads(threads);
  vpr::SetLogLevel(vpr::LogLevel::kInfo);  // the library logs each fit stage as it ends (stderr)

  std::printf("pca_fit_bench: n=%lld d=%lld k=%lld rank=%lld decay=%.2f threads=%d OPENBLAS_CORETYPE=%s\n",
              static_cast<long long>(n), static_cast<long long>(d), static_cast<long long>(k),
              static_cast<long long>(rank), decay, threads, std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(unset)");
  std::printf("  X is %.2f GiB float32\n", static_cast<double>(n) * static_cast<double>(d) * 4 / (1 << 30));
  auto t0 = Clock::now();
  Synthetic syn = MakeSpectrum(n, d, rank, decay, seed, threads);
  std::printf("  s_0 = %.4g, s_k-1 = %.4g, s_2k-1 / s_k-1 = %.3f\n", syn.s[0], syn.s[k - 1],
              2 * k <= rank ? syn.s[2 * k - 1] / syn.s[k - 1] : 0.0);
  std::fflush(stdout);

  std::vector<std::string> solvers;
  if (solver == "both")
    solvers = {"exact", "block-krylov"};
  else if (solver == "all")
    solvers = {"exact", "randomized", "block-krylov"};
  else
    solvers = {solver};
  const double sgemm = sgemm_seconds > 0 ? MeasureSgemmGflops(threads, sgemm_seconds) : 0;
  std::printf("  sgemm rate (%d x single-threaded 1024 x 1024 x 8192): %.1f GFLOP/s\n", threads, sgemm);
  std::vector<vpr::PcaModel> models;
  for (size_t si = 0; si < solvers.size(); ++si) {
    t0 = Clock::now();
    if (syn.v.empty()) MakeV(syn, vpr::DeriveSeed(seed, 1), threads);
    std::unique_ptr<float[]> x = Generate(syn, seed, threads);
    if (si + 1 == solvers.size()) std::vector<float>().swap(syn.us);  // (= {} keeps the capacity)
    std::vector<float>().swap(syn.v);  // d x rank: not held during the fit (rebuilt for the accuracy figures)
    std::printf("[%s] generated X in %.1f s; RSS %.2f GiB, peak so far %.2f GiB\n", solvers[si].c_str(), Seconds(t0),
                StatusGiB("VmRSS:"), StatusGiB("VmHWM:"));
    std::fflush(stdout);
    const bool reset = ResetPeak();
    vpr::PcaFitOptions o;
    o.n_components = k;
    o.solver = vpr::ParseEnum<vpr::PcaSolver>(solvers[si], "--solver");
    o.power_iterations = power_iterations;
    o.oversamples = oversamples;
    o.krylov_depth = krylov_depth;
    o.threads = threads;
    vpr::PcaFitReport rep;
    t0 = Clock::now();
    const double cpu0 = CpuSeconds();
    models.push_back(vpr::FitPca(x.get(), n, d, o, &rep));
    const double fit_s = Seconds(t0), fit_cpu = CpuSeconds() - cpu0;
    std::printf("[%s] fit (%s, oversamples %lld, power iterations / depth %d, Krylov basis %lld) took %.1f s wall, "
                "%.1f s CPU; peak RSS during the fit %.2f GiB%s\n",
                solvers[si].c_str(), rep.solver.c_str(), static_cast<long long>(rep.oversamples),
                rep.power_iterations, static_cast<long long>(rep.basis_dim), fit_s, fit_cpu, StatusGiB("VmHWM:"),
                reset ? "" : " (peak reset unsupported: whole run)");
    double products_gflop = 0, products_s = 0;
    for (const auto& [stage, sec] : rep.stage_seconds) {
      const double gf = StageGflop(stage, rep, n, d, k);
      products_gflop += gf;
      if (gf > 0) products_s += sec;
      if (gf > 0 && sgemm > 0)
        std::printf("    %-28s %8.2f s  %7.1f GFLOP/s in products with X (%.2f of sgemm)\n", stage.c_str(), sec,
                    gf / sec, gf / sec / sgemm);
      else
        std::printf("    %-28s %8.2f s\n", stage.c_str(), sec);
    }
    if (sgemm > 0)
      std::printf("    products with X: %.0f GFLOP in %.1f s; bound at the measured sgemm rate %.1f s; whole fit %.2f x "
                  "that bound\n",
                  products_gflop, products_s, products_gflop / sgemm, fit_s / (products_gflop / sgemm));
    MakeV(syn, vpr::DeriveSeed(seed, 1), threads);
    ReportAccuracy(syn, models.back());
    std::fflush(stdout);
  }

  // The transform on fresh rows: float32 vs float64 (both L2-normalised), fitted vs exact model.
  t0 = Clock::now();
  const std::vector<float> fresh = FreshRows(syn, rows, seed);
  const std::vector<double> fresh64(fresh.begin(), fresh.end());
  const vpr::PcaModel truth = TrueModel(syn, models.back());
  std::vector<float> p64(static_cast<size_t>(rows * k)), p32(p64.size()), pt(p64.size());
  auto t1 = Clock::now();
  vpr::PcaProjector(models.back(), vpr::PcaPrecision::kFloat64, threads).Apply(fresh64.data(), rows, p64.data(), true);
  const double s64 = Seconds(t1);
  t1 = Clock::now();
  vpr::PcaProjector(models.back(), vpr::PcaPrecision::kFloat32, threads).Apply(fresh64.data(), rows, p32.data(), true);
  const double s32 = Seconds(t1);
  vpr::PcaProjector(truth, vpr::PcaPrecision::kFloat64, threads).Apply(fresh64.data(), rows, pt.data(), true);
  std::printf("transform of %lld fresh rows (whitened, L2-normalised): float64 %.2f s, float32 %.2f s\n",
              static_cast<long long>(rows), s64, s32);
  std::printf("  max |float32 - float64| = %.3g\n", MaxAbsDiff(p32, p64));
  std::printf("  max |fitted (%s) - exact model| (float64) = %.3g\n", models.back().solver.c_str(), MaxAbsDiff(p64, pt));
  if (models.size() == 2) {
    std::vector<float> pe(p64.size());
    vpr::PcaProjector(models[0], vpr::PcaPrecision::kFloat64, threads).Apply(fresh64.data(), rows, pe.data(), true);
    std::printf("  max |exact fit - exact model| (float64) = %.3g\n", MaxAbsDiff(pe, pt));
    std::printf("  max |randomized - exact fit| (float64) = %.3g\n", MaxAbsDiff(p64, pe));
    double max_rel = 0, min_cos = 1;
    for (int64_t c = 0; c < k; ++c) {
      max_rel = std::max(max_rel, std::abs(models[1].explained_variance[c] / models[0].explained_variance[c] - 1.0));
      double dot = 0;
      for (int64_t j = 0; j < d; ++j) dot += double{models[0].components[c * d + j]} * models[1].components[c * d + j];
      min_cos = std::min(min_cos, dot);
    }
    std::printf("  randomized vs exact fit: max ev rel diff %.3g, min signed cos %.9f\n", max_rel, min_cos);
  }
  std::printf("overall peak RSS %.2f GiB\n", StatusGiB("VmHWM:"));
  return 0;
}
