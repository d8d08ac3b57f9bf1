#include "aggregate/pca.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "io/hdf5.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

double Dot(const float* a, const float* b, int64_t d) {
  double s = 0;
  for (int64_t j = 0; j < d; ++j) s += double{a[j]} * b[j];
  return s;
}

double MaxAbsDiff(const std::vector<float>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(double{a[i]} - b[i]));
  return m;
}

double MaxAbsDiff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(double{a[i]} - double{b[i]}));
  return m;
}

// Points x_i = (1, 1) + t_i (1, 2) with t = (-2, -1, 3): one direction (1, 2)/sqrt(5), centred coordinates
// t_i sqrt(5), S^2 = 5 * 14 = 70, explained variance 70 / 2 = 35 = total variance (7 + 28).
std::vector<float> LinePoints2D() { return {-1, -3, 0, -1, 4, 7}; }

TEST(Pca, TinyLineExactByHand) {
  for (const char* solver : {"exact", "exact-gram", "exact-covariance"}) {
    SCOPED_TRACE(solver);
    std::vector<float> x = LinePoints2D();
    PcaFitOptions o;
    o.n_components = 1;
    o.solver = ParseEnum<PcaSolver>(solver, "pca.solver");
    PcaFitReport rep;
    const PcaModel m = FitPca(x.data(), 3, 2, o, &rep);
    EXPECT_EQ(rep.solver, std::string(solver) == "exact" ? "exact-covariance" : solver);
    EXPECT_EQ(m.solver, rep.solver);
    ASSERT_EQ(m.mean.size(), 2u);
    EXPECT_FLOAT_EQ(m.mean[0], 1.0f);
    EXPECT_FLOAT_EQ(m.mean[1], 1.0f);
    EXPECT_NEAR(m.explained_variance[0], 35.0f, 1e-4);
    EXPECT_NEAR(m.singular_values[0], std::sqrt(70.0f), 1e-5);
    EXPECT_NEAR(m.explained_variance_ratio[0], 1.0f, 1e-6);
    EXPECT_NEAR(m.noise_variance, 0.0, 1e-4);
    // svd_flip: the sample with the largest |u| is t = 3 (index 2), whose coordinate must be positive.
    EXPECT_NEAR(m.components[0], 1.0 / std::sqrt(5.0), 1e-6);
    EXPECT_NEAR(m.components[1], 2.0 / std::sqrt(5.0), 1e-6);
    EXPECT_EQ(m.n_samples, 3);
    // The caller's buffer was centred in place.
    EXPECT_FLOAT_EQ(x[4], 3.0f);
    EXPECT_FLOAT_EQ(x[5], 6.0f);

    // transform((4, 7)) = 3 sqrt(5) / sqrt(35) = 3 / sqrt(7); normalised: 1.
    const std::vector<double> q = {4, 7, 1, 1};
    for (PcaPrecision p : {PcaPrecision::kFloat32, PcaPrecision::kFloat64}) {
      float out[2];
      PcaTransform(m, q.data(), 2, out, p, false);
      EXPECT_NEAR(out[0], 3.0 / std::sqrt(7.0), 1e-6);
      EXPECT_NEAR(out[1], 0.0, 1e-6);
      PcaTransform(m, q.data(), 1, out, p, true);
      EXPECT_NEAR(out[0], 1.0, 1e-7);
    }
  }
}

TEST(Pca, SignFollowsLargestLeftSingularEntry) {
  // Same line, t = (2, 1, -3): now the largest |t| is negative, so the component flips to -(1, 2)/sqrt(5).
  std::vector<float> x = {3, 5, 2, 3, -2, -5};
  PcaFitOptions o;
  o.n_components = 1;
  const PcaModel m = FitPca(x.data(), 3, 2, o);
  EXPECT_NEAR(m.components[0], -1.0 / std::sqrt(5.0), 1e-6);
  EXPECT_NEAR(m.components[1], -2.0 / std::sqrt(5.0), 1e-6);
}

TEST(Pca, NoWhitening) {
  std::vector<float> x = LinePoints2D();
  PcaFitOptions o;
  o.n_components = 1;
  o.whiten = false;
  const PcaModel m = FitPca(x.data(), 3, 2, o);
  const std::vector<float> q = {4, 7};
  float out = 0;
  PcaTransform(m, q.data(), 1, &out, PcaPrecision::kFloat32, false);
  EXPECT_NEAR(out, 3.0 * std::sqrt(5.0), 1e-5);
}

TEST(Pca, RankDeficientDataAreRejected) {
  std::vector<float> x = LinePoints2D();
  PcaFitOptions o;
  o.n_components = 2;
  EXPECT_THROW_WITH(FitPca(x.data(), 3, 2, o), "numerical rank 1", "n_components = 2");
}

TEST(Pca, BadInputsAndOptions) {
  std::vector<float> x = LinePoints2D();
  PcaFitOptions o;
  o.n_components = 3;
  EXPECT_THROW_WITH(FitPca(x.data(), 3, 2, o), "pca.n_components = 3", "min(3, 2)");
  o.n_components = 1;
  EXPECT_THROW_WITH(FitPca(x.data(), 1, 2, o), "1 samples");
  x[3] = std::nanf("");
  EXPECT_THROW_WITH(FitPca(x.data(), 3, 2, o), "sample 1 feature 1 is nan");
  EXPECT_THROW_WITH(ParseEnum<PcaSolver>("arpack", "pca.solver"), "pca.solver: 'arpack'", "exact-gram");
  PcaFitOptions bad;
  bad.power_iterations = -1;
  EXPECT_THROW_WITH(bad.Check(), "pca.power_iterations = -1");
  bad = {};
  bad.oversamples = -5;
  EXPECT_THROW_WITH(bad.Check(), "pca.oversamples = -5");
  bad = {};
  bad.exact_max_dim = 1000000;
  EXPECT_THROW_WITH(bad.Check(), "pca.exact_max_dim = 1000000");
}

TEST(Pca, ModelCheckNamesTheField) {
  PcaModel m;
  m.n_components = 2;
  m.dim = 3;
  m.mean = {0, 0, 0};
  m.components = {1, 0, 0, 0, 1, 0};
  m.explained_variance = {2, 1};
  EXPECT_NO_THROW(m.Check());
  PcaModel b = m;
  b.components.pop_back();
  EXPECT_THROW_WITH(b.Check(), "components_ has 5 values", "n_components * dim = 6");
  b = m;
  b.components[4] = std::nanf("");
  EXPECT_THROW_WITH(b.Check(), "components_[1, 1] is nan");
  b = m;
  b.explained_variance[1] = 0;
  EXPECT_THROW_WITH(b.Check(), "explained_variance_[1] = 0");
  b.whiten = false;
  EXPECT_NO_THROW(b.Check());
  b = m;
  b.singular_values = {1};
  EXPECT_THROW_WITH(b.Check(), "singular_values_ has 1 values");
}

TEST(Pca, SklearnRoundTrip) {
  PcaModel m;
  m.n_components = 1;
  m.dim = 2;
  m.n_samples = 7;
  m.mean = {0.5f, 1};
  m.components = {0.6f, 0.8f};
  m.explained_variance = {3};
  m.explained_variance_ratio = {0.75f};
  m.singular_values = {3};
  m.noise_variance = 0.25;
  m.solver = "randomized";
  const SklearnPca s = m.ToSklearn();
  EXPECT_EQ(s.n_features, 2);
  EXPECT_EQ(s.svd_solver, "randomized");
  EXPECT_TRUE(s.whiten);
  const PcaModel r = PcaModel::FromSklearn(s);
  EXPECT_EQ(r.components, m.components);
  EXPECT_EQ(r.mean, m.mean);
  EXPECT_EQ(r.explained_variance, m.explained_variance);
  EXPECT_EQ(r.n_samples, 7);
  EXPECT_DOUBLE_EQ(r.noise_variance, 0.25);
  EXPECT_EQ(r.solver, "sklearn-randomized");
}

TEST(Pca, GaussianStreamIsSeededAndStandard) {
  GaussianStream a(7), b(7), c(8);
  double s = 0, s2 = 0;
  bool differs = false;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = a.Next();
    EXPECT_EQ(v, b.Next());
    differs |= v != c.Next();
    s += v;
    s2 += v * v;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(1, 1));
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(2, 0));
}

// n x d data with singular values decaying like 0.8^i over `rank` directions plus small isotropic noise.
std::vector<float> DecayingData(int64_t n, int64_t d, int64_t rank, uint64_t seed) {
  GaussianStream g(seed);
  std::vector<double> u(static_cast<size_t>(n * rank)), v(static_cast<size_t>(rank * d));
  for (auto& e : u) e = g.Next();
  for (auto& e : v) e = g.Next() / std::sqrt(static_cast<double>(d));
  std::vector<float> x(static_cast<size_t>(n * d));
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < d; ++j) {
      double s = 0.3 + 0.01 * static_cast<double>(j % 7) + 1e-3 * g.Next();
      double scale = 1.0;
      for (int64_t r = 0; r < rank; ++r, scale *= 0.8) s += scale * u[i * rank + r] * v[r * d + j];
      x[i * d + j] = static_cast<float>(s);
    }
  }
  return x;
}

void ExpectModelsAgree(const PcaModel& ref, const PcaModel& m, int64_t check_components, double ev_rel,
                       double min_cos) {
  ASSERT_EQ(ref.n_components, m.n_components);
  ASSERT_EQ(ref.dim, m.dim);
  EXPECT_LE(MaxAbsDiff(ref.mean, m.mean), 1e-6);
  for (int64_t c = 0; c < check_components; ++c) {
    SCOPED_TRACE(c);
    EXPECT_NEAR(m.explained_variance[c], ref.explained_variance[c], ev_rel * ref.explained_variance[c]);
    EXPECT_NEAR(m.singular_values[c], ref.singular_values[c], ev_rel * ref.singular_values[c]);
    EXPECT_NEAR(m.explained_variance_ratio[c], ref.explained_variance_ratio[c],
                ev_rel * ref.explained_variance_ratio[c]);
    const double cos = Dot(ref.components.data() + c * ref.dim, m.components.data() + c * m.dim, m.dim);
    EXPECT_GT(cos, min_cos) << "positive: same svd_flip sign";
  }
}

TEST(Pca, ExactSolversAndRandomizedAgree) {
  const int64_t n = 300, d = 200, k = 16;
  const std::vector<float> data = DecayingData(n, d, 40, 3);
  auto fit = [&](const std::string& solver, int threads, PcaFitReport* rep = nullptr) {
    std::vector<float> x = data;
    PcaFitOptions o;
    o.n_components = k;
    o.solver = ParseEnum<PcaSolver>(solver, "pca.solver");
    o.threads = threads;
    return FitPca(x.data(), n, d, o, rep);
  };
  const PcaModel cov = fit("exact-covariance", 1);
  const PcaModel gram = fit("exact-gram", 1);
  ExpectModelsAgree(cov, gram, k, 1e-5, 1 - 1e-6);
  EXPECT_NEAR(cov.noise_variance, gram.noise_variance, 1e-6 * cov.noise_variance);
  PcaFitReport rep;
  const PcaModel rnd = fit("randomized", 1, &rep);
  EXPECT_EQ(rep.solver, "randomized");
  EXPECT_EQ(rep.oversamples, 16);  // auto: max(10, k)
  EXPECT_EQ(rnd.seed, 42u);
  ExpectModelsAgree(cov, rnd, k, 1e-4, 0.9999);
  // Same result at any thread count (fixed partitions; OpenBLAS level-3 splits outputs, not sums).
  const PcaModel rnd2 = fit("randomized", 2);
  EXPECT_EQ(rnd.components, rnd2.components);
  EXPECT_EQ(rnd.explained_variance, rnd2.explained_variance);
  EXPECT_EQ(rnd.mean, rnd2.mean);
  const PcaModel gram2 = fit("exact-gram", 2);
  EXPECT_EQ(gram.components, gram2.components);
}

TEST(Pca, BlockKrylovAgreesWithExactAndIsThreadCountIndependent) {
  const int64_t n = 300, d = 200, k = 16;
  const std::vector<float> data = DecayingData(n, d, 40, 3);
  auto fit = [&](PcaSolver solver, int threads, PcaFitReport* rep = nullptr) {
    std::vector<float> x = data;
    PcaFitOptions o;
    o.n_components = k;
    o.solver = solver;
    o.threads = threads;
    return FitPca(x.data(), n, d, o, rep);
  };
  const PcaModel exact = fit(PcaSolver::kExact, 1);
  PcaFitReport rep;
  const PcaModel bk = fit(PcaSolver::kBlockKrylov, 1, &rep);
  EXPECT_EQ(rep.solver, "block-krylov");
  EXPECT_EQ(bk.solver, "block-krylov");
  EXPECT_EQ(rep.oversamples, 10);       // auto
  EXPECT_EQ(rep.power_iterations, 3);   // krylov_depth
  EXPECT_EQ(bk.seed, 42u);
  ExpectModelsAgree(exact, bk, k, 1e-5, 1 - 1e-6);
  // A difference of nearly equal sums: 4e-5 relative measured.
  EXPECT_NEAR(bk.noise_variance, exact.noise_variance, 1e-4 * exact.noise_variance);
  const PcaModel bk2 = fit(PcaSolver::kBlockKrylov, 2);
  EXPECT_EQ(bk.components, bk2.components);
  EXPECT_EQ(bk.explained_variance, bk2.explained_variance);
  EXPECT_EQ(bk.singular_values, bk2.singular_values);
}

// Full-rank data whose eigenvalues decay like 1/j (x_ij = g_ij / sqrt(j + 1)): the slow decay of VLAD spectra.
TEST(Pca, BlockKrylovOnASlowlyDecayingFullRankSpectrum) {
  const int64_t n = 1200, d = 600, k = 24;
  GaussianStream g(5);
  std::vector<float> data(static_cast<size_t>(n * d));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < d; ++j) data[i * d + j] = static_cast<float>(g.Next() / std::sqrt(j + 1.0));
  std::vector<float> a = data, b = data;
  PcaFitOptions o;
  o.n_components = k;
  o.solver = PcaSolver::kExact;
  const PcaModel exact = FitPca(a.data(), n, d, o);
  o.solver = PcaSolver::kBlockKrylov;
  o.krylov_depth = 5;
  const PcaModel bk = FitPca(b.data(), n, d, o);
  ExpectModelsAgree(exact, bk, k, 1e-4, 0.9999);
}

// Columns of a seeded Gaussian n x r matrix made orthonormal (modified Gram-Schmidt twice, float64), and
// orthogonal to the constant vector when `centred`. Column-major.
std::vector<double> OrthonormalColumns(int64_t n, int64_t r, bool centred, uint64_t seed) {
  GaussianStream g(seed);
  std::vector<double> q(static_cast<size_t>(n * r));
  for (auto& e : q) e = g.Next();
  for (int64_t c = 0; c < r; ++c) {
    double* col = q.data() + c * n;
    for (int pass = 0; pass < 2; ++pass) {
      if (centred) {
        double mean = 0;
        for (int64_t i = 0; i < n; ++i) mean += col[i] / static_cast<double>(n);
        for (int64_t i = 0; i < n; ++i) col[i] -= mean;
      }
      for (int64_t p = 0; p < c; ++p) {
        const double* prev = q.data() + p * n;
        double dot = 0;
        for (int64_t i = 0; i < n; ++i) dot += prev[i] * col[i];
        for (int64_t i = 0; i < n; ++i) col[i] -= dot * prev[i];
      }
      double norm = 0;
      for (int64_t i = 0; i < n; ++i) norm += col[i] * col[i];
      for (int64_t i = 0; i < n; ++i) col[i] /= std::sqrt(norm);
    }
  }
  return q;
}

// Row-major n x d data 0.3 + U diag(s) V^T with U (n x r, centred) and V (d x r) orthonormal, r = s.size(): the
// centred data have exactly the singular values s and rank r (up to the float32 rounding of X), ties included.
std::vector<float> SpectrumData(int64_t n, int64_t d, const std::vector<double>& s, uint64_t seed) {
  const int64_t r = static_cast<int64_t>(s.size());
  const std::vector<double> u = OrthonormalColumns(n, r, true, seed), v = OrthonormalColumns(d, r, false, seed + 1);
  std::vector<float> x(static_cast<size_t>(n * d));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < d; ++j) {
      double e = 0.3;
      for (int64_t c = 0; c < r; ++c) e += u[c * n + i] * s[c] * v[c * d + j];
      x[i * d + j] = static_cast<float>(e);
    }
  return x;
}

// Upper bound on the sine of the largest principal angle between the spans of the first k components of two
// models: |(I - A A^T) B|_F (A, B: d x k, orthonormal), formed directly (k - |A^T B|_F^2 would cancel to the
// float32 rounding of the components, ~3e-4).
double SubspaceSinBound(const PcaModel& a, const PcaModel& b, int64_t k) {
  const int64_t d = a.dim;
  double ss = 0;
  std::vector<double> r(static_cast<size_t>(d));
  for (int64_t j = 0; j < k; ++j) {
    const float* bj = b.components.data() + j * d;
    for (int64_t t = 0; t < d; ++t) r[t] = bj[t];
    for (int64_t i = 0; i < k; ++i) {
      const float* ai = a.components.data() + i * d;
      const double dot = Dot(ai, bj, d);
      for (int64_t t = 0; t < d; ++t) r[t] -= dot * ai[t];
    }
    for (int64_t t = 0; t < d; ++t) ss += r[t] * r[t];
  }
  return std::sqrt(ss);
}

struct KrylovCase {
  const char* name;
  int64_t n, d, k;
  std::vector<float> data;
  int64_t oversamples = -1;
  bool distinct = true;  // distinct singular values among the first k + 1: components comparable one by one
};

// Krylov spaces that run out of directions before (q + 1) b: exactly low rank, geometric decay below float32
// resolution, repeated rows, repeated and zero singular values, few samples, few features. The new block then
// lies (numerically) inside the basis and has to be deflated. Against the exact solver: explained variances
// within 1e-5 relative, the k-dimensional subspace within sin(angle) <= 1e-5 (4.4e-6 measured), components (where the singular
// values are distinct) within cos > 1 - 1e-6 with the same svd_flip sign; bitwise the same at 1 and 2 threads.
TEST(Pca, BlockKrylovDeflatesExhaustedKrylovSpaces) {
  std::vector<double> geometric(60), ties = {8, 8, 8, 4, 4, 2};
  for (size_t j = 0; j < geometric.size(); ++j) geometric[j] = std::pow(0.7, static_cast<double>(j));
  for (int j = 0; j < 10; ++j) ties.push_back(1);
  for (int j = 1; j <= 10; ++j) ties.push_back(std::pow(0.5, j));
  std::vector<float> repeated = DecayingData(40, 300, 20, 21), many_rows;
  for (int copy = 0; copy < 10; ++copy) many_rows.insert(many_rows.end(), repeated.begin(), repeated.end());
  std::vector<KrylovCase> cases;
  cases.push_back({"rank 12", 300, 200, 8, SpectrumData(300, 200, std::vector<double>(geometric.begin(), geometric.begin() + 12), 31)});
  cases.push_back({"geometric 0.7^j", 300, 200, 10, SpectrumData(300, 200, geometric, 32)});
  cases.push_back({"ties and zeros", 400, 300, 6, SpectrumData(400, 300, ties, 33), -1, false});
  cases.push_back({"40 rows repeated 10 times", 400, 300, 16, many_rows});
  cases.push_back({"50 samples", 50, 400, 10, DecayingData(50, 400, 40, 34)});
  cases.push_back({"30 features", 400, 30, 5, DecayingData(400, 30, 40, 35)});
  cases.push_back({"rank 6 + noise, 22 oversamples", 200, 120, 4, DecayingData(200, 120, 6, 11), 22});
  for (const KrylovCase& c : cases) {
    SCOPED_TRACE(c.name);
    auto fit = [&](PcaSolver solver, int threads, PcaFitReport* rep) {
      std::vector<float> x = c.data;
      PcaFitOptions o;
      o.n_components = c.k;
      o.solver = solver;
      o.oversamples = c.oversamples;
      o.threads = threads;
      return FitPca(x.data(), c.n, c.d, o, rep);
    };
    PcaFitReport rep, rep2;
    const PcaModel exact = fit(PcaSolver::kExact, 1, &rep);
    const PcaModel bk = fit(PcaSolver::kBlockKrylov, 1, &rep);
    const double sin_bound = SubspaceSinBound(exact, bk, c.k);
    std::printf("[ %s ] block %lld, depth %d, basis %lld: subspace sin <= %.3g\n", c.name,
                static_cast<long long>(c.k + rep.oversamples), rep.power_iterations,
                static_cast<long long>(rep.basis_dim), sin_bound);
    EXPECT_LE(rep.basis_dim, (rep.power_iterations + 1) * (c.k + rep.oversamples));
    EXPECT_LE(sin_bound, 1e-5);
    ExpectModelsAgree(exact, bk, c.distinct ? c.k : 0, 1e-5, 1 - 1e-6);
    for (int64_t j = 0; j < c.k; ++j)
      EXPECT_NEAR(bk.explained_variance[j], exact.explained_variance[j], 1e-5 * exact.explained_variance[j]) << j;
    const PcaModel bk2 = fit(PcaSolver::kBlockKrylov, 2, &rep2);
    EXPECT_EQ(rep2.basis_dim, rep.basis_dim);
    EXPECT_EQ(bk2.components, bk.components);
    EXPECT_EQ(bk2.explained_variance, bk.explained_variance);
  }
}

// Fewer directions than components: refused like the exact solver does, naming the rank.
TEST(Pca, BlockKrylovRefusesDataOfRankBelowTheComponents) {
  const std::vector<float> data = SpectrumData(200, 100, {3, 2, 1}, 41);
  for (PcaSolver solver : {PcaSolver::kExact, PcaSolver::kBlockKrylov}) {
    SCOPED_TRACE(EnumName(solver));
    std::vector<float> x = data;
    PcaFitOptions o;
    o.n_components = 5;
    o.solver = solver;
    // (block-krylov may count a float32 rounding direction: rank 3 or 4.)
    EXPECT_THROW_WITH(FitPca(x.data(), 200, 100, o), "numerical rank", "< n_components = 5");
  }
}

TEST(Pca, AutoChoosesBlockKrylovAboveTheExactLimit) {
  const int64_t n = 300, d = 200, k = 8;
  const std::vector<float> data = DecayingData(n, d, 40, 7);
  std::vector<float> x = data, y = data;
  PcaFitOptions o;
  o.n_components = k;
  o.exact_max_dim = 100;
  PcaFitReport rep;
  const PcaModel m = FitPca(x.data(), n, d, o, &rep);
  EXPECT_EQ(rep.solver, "block-krylov");
  EXPECT_EQ(m.solver, "block-krylov");
  EXPECT_EQ(m.ToSklearn().svd_solver, "randomized");
  o.solver = PcaSolver::kBlockKrylov;
  EXPECT_EQ(FitPca(y.data(), n, d, o).components, m.components);
  PcaFitOptions bad;
  bad.krylov_depth = 0;
  EXPECT_THROW_WITH(bad.Check(), "pca.krylov_depth = 0");
  bad = PcaFitOptions{};
  bad.krylov_start_iterations = -1;
  EXPECT_THROW_WITH(bad.Check(), "pca.krylov_start_iterations = -1");
}

TEST(Pca, RandomizedOnLowRankDataFallsBackToHouseholder) {
  // Rank 6 (+1e-3 noise) with k + p = 26 > rank: the range blocks are ill-conditioned, CholeskyQR2 refuses
  // them and Householder QR takes over; the result must still be the exact one.
  const int64_t n = 200, d = 120, k = 4;
  const std::vector<float> data = DecayingData(n, d, 6, 11);
  std::vector<float> a = data, b = data;
  PcaFitOptions o;
  o.n_components = k;
  o.solver = PcaSolver::kExact;
  const PcaModel exact = FitPca(a.data(), n, d, o);
  o.solver = PcaSolver::kRandomized;
  o.oversamples = 22;
  const PcaModel rnd = FitPca(b.data(), n, d, o);
  ExpectModelsAgree(exact, rnd, k, 1e-5, 1 - 1e-6);
}

TEST(Pca, TransformPrecisionsAndThreadsAgree) {
  const int64_t n = 300, d = 200, k = 16;
  std::vector<float> x = DecayingData(n, d, 40, 5);
  const std::vector<float> original = x;
  PcaFitOptions o;
  o.n_components = k;
  const PcaModel m = FitPca(x.data(), n, d, o);
  std::vector<double> x64(original.begin(), original.end());
  std::vector<float> a(n * k), b(n * k), c(n * k), e(n * k);
  PcaProjector(m, PcaPrecision::kFloat64, 1).Apply(x64.data(), n, a.data(), true);
  PcaProjector(m, PcaPrecision::kFloat64, 2).Apply(x64.data(), n, b.data(), true);
  PcaProjector(m, PcaPrecision::kFloat32, 1).Apply(original.data(), n, c.data(), true);
  PcaProjector(m, PcaPrecision::kFloat32, 1).Apply(x64.data(), n, e.data(), true);
  EXPECT_EQ(a, b);
  EXPECT_LT(MaxAbsDiff(a, c), 1e-5);
  EXPECT_LT(MaxAbsDiff(a, e), 1e-5);
  for (int64_t i = 0; i < n; ++i) EXPECT_NEAR(Dot(a.data() + i * k, a.data() + i * k, k), 1.0, 1e-6);
}

// The IoU filter selects database rows after the PCA (experiment/iou_tables.h): a row projected in a batch of
// all its image group's rows and the same row projected in the batch of the kept rows only may differ by the
// GEMM's blocking, and by no more than rounding. The pipeline always projects the full, fixed groups, so its
// results stay deterministic; this bounds how far they can be from projecting the kept rows alone.
TEST(Pca, ARowsProjectionDependsOnItsBatchOnlyByRounding) {
  const int64_t n = 257, d = 192, k = 24;
  std::vector<float> x = DecayingData(n, d, 40, 11);
  const std::vector<double> x64(x.begin(), x.end());
  PcaFitOptions o;
  o.n_components = k;
  const PcaModel m = FitPca(x.data(), n, d, o);
  for (const PcaPrecision precision : {PcaPrecision::kFloat64, PcaPrecision::kFloat32}) {
    const PcaProjector proj(m, precision, 1);
    std::vector<float> all(n * k);
    proj.Apply(x64.data(), n, all.data(), true);
    // Every third row, as one smaller batch.
    std::vector<int64_t> rows;
    for (int64_t i = 0; i < n; i += 3) rows.push_back(i);
    std::vector<double> sub;
    for (int64_t i : rows) sub.insert(sub.end(), x64.begin() + i * d, x64.begin() + (i + 1) * d);
    std::vector<float> part(rows.size() * k);
    proj.Apply(sub.data(), static_cast<int64_t>(rows.size()), part.data(), true);
    double worst = 0;
    for (size_t r = 0; r < rows.size(); ++r)
      for (int64_t j = 0; j < k; ++j)
        worst = std::max(worst, std::abs(double{part[r * k + j]} - all[rows[r] * k + j]));
    // float64 (the default): 1e-6; float32 (sgemm blocking on float32 inputs): within its own 1e-5 tolerance.
    EXPECT_LE(worst, precision == PcaPrecision::kFloat64 ? 1e-6 : 1e-5) << EnumName(precision);
    // Projecting the same batch twice is bit-identical (the pipeline's groups are fixed).
    std::vector<float> again(n * k);
    proj.Apply(x64.data(), n, again.data(), true);
    EXPECT_EQ(again, all);
  }
}

// ---------------------------------------------------------------------------------------------------------
// Parity with the reference (sklearn 1.2 PCA(32, whiten=True, svd_solver="arpack") on vlad/oK/db).

struct Fixture {
  std::vector<float> db, q;
  int64_t n_db = 0, n_q = 0, dim = 0;
  PcaModel sk;
  std::vector<double> db_proj, db_proj_l2, q_proj_l2;
};

Fixture LoadFixture(int order) {
  const auto path = test::SegvladDevDir() / "reference_outputs.h5";
  const h5::File f = h5::File::OpenRead(path);
  const std::string g = "pca/o" + std::to_string(order) + "/", v = "vlad/o" + std::to_string(order) + "/";
  Fixture fx;
  h5::DatasetInfo info;
  fx.db = f.ReadFloats(v + "db", &info);
  fx.n_db = info.dims.at(0);
  fx.dim = info.dims.at(1);
  fx.q = f.ReadFloats(v + "q", &info);
  fx.n_q = info.dims.at(0);
  fx.sk.mean = f.ReadFloats(g + "mean_");
  fx.sk.components = f.ReadFloats(g + "components_", &info);
  fx.sk.n_components = info.dims.at(0);
  fx.sk.dim = info.dims.at(1);
  fx.sk.n_samples = fx.n_db;
  fx.sk.whiten = true;
  fx.sk.explained_variance = f.ReadFloats(g + "explained_variance_");
  fx.sk.explained_variance_ratio = f.ReadFloats(g + "explained_variance_ratio_");
  fx.sk.singular_values = f.ReadFloats(g + "singular_values_");
  fx.sk.solver = "sklearn-arpack";
  fx.sk.Check();
  fx.db_proj = f.ReadDoubles(g + "db_proj");
  fx.db_proj_l2 = f.ReadDoubles(g + "db_proj_l2");
  fx.q_proj_l2 = f.ReadDoubles(g + "q_proj_l2");
  return fx;
}

class PcaFixture : public ::testing::TestWithParam<int> {};

TEST_P(PcaFixture, TransformMatchesReference) {
  const Fixture fx = LoadFixture(GetParam());
  const int64_t k = fx.sk.n_components;
  ASSERT_EQ(k, 32);
  ASSERT_EQ(fx.dim, fx.sk.dim);
  std::vector<float> p64(fx.n_db * k), p32(fx.n_db * k), raw(fx.n_db * k), q64(fx.n_q * k);
  PcaTransform(fx.sk, fx.db.data(), fx.n_db, p64.data(), PcaPrecision::kFloat64, true);
  PcaTransform(fx.sk, fx.db.data(), fx.n_db, p32.data(), PcaPrecision::kFloat32, true);
  PcaTransform(fx.sk, fx.db.data(), fx.n_db, raw.data(), PcaPrecision::kFloat64, false);
  PcaTransform(fx.sk, fx.q.data(), fx.n_q, q64.data(), PcaPrecision::kFloat64, true);
  const double d64 = MaxAbsDiff(p64, fx.db_proj_l2), d32 = MaxAbsDiff(p32, fx.db_proj_l2),
               draw = MaxAbsDiff(raw, fx.db_proj), dq = MaxAbsDiff(q64, fx.q_proj_l2), d3264 = MaxAbsDiff(p32, p64);
  std::printf("[ pca o%d ] transform max|diff| vs reference: db_proj_l2 f64 %.3g, f32 %.3g; db_proj f64 %.3g; "
              "q_proj_l2 f64 %.3g; f32 vs f64 %.3g\n",
              GetParam(), d64, d32, draw, dq, d3264);
  // The reference transformed float64 VLADs; the file stores their float32 rounding (inputs differ by ~1e-8).
  EXPECT_LT(d64, 1e-6);
  EXPECT_LT(dq, 1e-6);
  EXPECT_LT(draw, 1e-5);
  EXPECT_LT(d32, 1e-5);
}

TEST_P(PcaFixture, FitMatchesSklearnArpack) {
  const Fixture fx = LoadFixture(GetParam());
  const int64_t k = fx.sk.n_components;
  // (block-krylov: BlockKrylovFitMatchesSklearnArpack.) The randomized solver is given 4k oversamples: order 0's
  // spectrum is flat (S_64 / S_32 = 0.81, S_160 / S_32 = 0.56) and the projection is sensitive to component
  // errors far below what |cos| shows.
  for (const char* solver : {"auto", "randomized"}) {
    SCOPED_TRACE(solver);
    std::vector<float> x = fx.db;
    PcaFitOptions o;
    o.n_components = k;
    o.solver = ParseEnum<PcaSolver>(solver, "pca.solver");
    o.oversamples = 4 * k;
    PcaFitReport rep;
    const PcaModel m = FitPca(x.data(), fx.n_db, fx.dim, o, &rep);
    if (std::string(solver) == "auto") {
      EXPECT_EQ(rep.solver, "exact-gram");
    }
    double max_ev_rel = 0, min_cos = 1;
    for (int64_t c = 0; c < k; ++c) {
      max_ev_rel = std::max(max_ev_rel, std::abs(m.explained_variance[c] / fx.sk.explained_variance[c] - 1.0));
      min_cos = std::min(min_cos, Dot(m.components.data() + c * fx.dim, fx.sk.components.data() + c * fx.dim, fx.dim));
    }
    std::vector<float> p(fx.n_db * k);
    PcaTransform(m, fx.db.data(), fx.n_db, p.data(), PcaPrecision::kFloat64, true);
    const double dproj = MaxAbsDiff(p, fx.db_proj_l2);
    std::printf("[ pca o%d %s ] fit vs sklearn: max|d mean| %.3g, max rel d ev %.3g, min signed cos %.9f, "
                "max|d db_proj_l2| %.3g\n",
                GetParam(), rep.solver.c_str(), MaxAbsDiff(m.mean, fx.sk.mean), max_ev_rel, min_cos, dproj);
    ExpectModelsAgree(fx.sk, m, k, 1e-4, 0.9999);
    EXPECT_LT(dproj, 1e-4);
  }
}

// block-krylov forced on the fixture's PCA inputs. With 4k oversamples at depth 3 the basis is clamped to
// (3 + 1) x 133 = 532 columns, the whole range of the centred 533-row data (order 3's repeated rows leave about 115
// directions), so later blocks lie mostly inside the earlier ones: the deflation case that a Cholesky QR basis
// got wrong (max |Q_i^T Q_j| 0.2-1 on orders 0-2, a failed factorisation on order 3). The default 10
// oversamples (b = 42) need depth 5 on order 0's flat spectrum for the 1e-4 bound on db_proj_l2 (depth 3:
// 1.6e-3, variances within 6.7e-6; the randomized solver's own default misses it too: 0.017). Same bounds
// as the exact and randomized solvers above, and bitwise the same at 1 and 2 threads.
TEST_P(PcaFixture, BlockKrylovFitMatchesSklearnArpack) {
  const Fixture fx = LoadFixture(GetParam());
  const int64_t k = fx.sk.n_components;
  for (const auto& [oversamples, depth] : {std::pair<int64_t, int>{4 * k, 3}, std::pair<int64_t, int>{-1, 5}}) {
    SCOPED_TRACE(oversamples);
    auto fit = [&](int threads, PcaFitReport* rep) {
      std::vector<float> x = fx.db;
      PcaFitOptions o;
      o.n_components = k;
      o.solver = PcaSolver::kBlockKrylov;
      o.oversamples = oversamples;
      o.krylov_depth = depth;
      o.threads = threads;
      return FitPca(x.data(), fx.n_db, fx.dim, o, rep);
    };
    PcaFitReport rep, rep2;
    const PcaModel m = fit(1, &rep);
    EXPECT_EQ(rep.solver, "block-krylov");
    double max_ev_rel = 0, min_cos = 1;
    for (int64_t c = 0; c < k; ++c) {
      max_ev_rel = std::max(max_ev_rel, std::abs(m.explained_variance[c] / fx.sk.explained_variance[c] - 1.0));
      min_cos = std::min(min_cos, Dot(m.components.data() + c * fx.dim, fx.sk.components.data() + c * fx.dim, fx.dim));
    }
    std::vector<float> p(fx.n_db * k);
    PcaTransform(m, fx.db.data(), fx.n_db, p.data(), PcaPrecision::kFloat64, true);
    const double dproj = MaxAbsDiff(p, fx.db_proj_l2);
    std::printf("[ pca o%d block-krylov, block %lld, depth %d, basis %lld ] fit vs sklearn: max rel d ev %.3g, min "
                "signed cos %.9f, max|d db_proj_l2| %.3g\n",
                GetParam(), static_cast<long long>(k + rep.oversamples), rep.power_iterations,
                static_cast<long long>(rep.basis_dim),
                max_ev_rel, min_cos, dproj);
    ExpectModelsAgree(fx.sk, m, k, 1e-4, 0.9999);
    EXPECT_LT(dproj, 1e-4);
    const PcaModel m2 = fit(2, &rep2);
    EXPECT_EQ(rep2.basis_dim, rep.basis_dim);
    EXPECT_EQ(m2.components, m.components);
    EXPECT_EQ(m2.explained_variance, m.explained_variance);
  }
}

INSTANTIATE_TEST_SUITE_P(Orders, PcaFixture, ::testing::Values(0, 1, 2, 3),
                         [](const auto& info) {
                           std::string name = "o";  // not "o" + to_string(): GCC 12's -Wrestrict false positive
                           name += std::to_string(info.param);
                           return name;
                         });

}  // namespace
}  // namespace vpr
