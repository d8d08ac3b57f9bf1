#include "aggregate/vlad_pca.h"

#include <cblas.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "util/blas.h"
#include "util/error.h"

namespace vpr {
namespace {

// Row-major C = alpha op(A) op(B) + beta C.
inline void Gemm(CBLAS_TRANSPOSE tb, int m, int n, int k, const double* a, int lda, const double* b, int ldb,
                 double beta, double* c, int ldc) {
  cblas_dgemm(CblasRowMajor, CblasNoTrans, tb, m, n, k, 1.0, a, lda, b, ldb, beta, c, ldc);
}
inline void Gemm(CBLAS_TRANSPOSE tb, int m, int n, int k, const float* a, int lda, const float* b, int ldb,
                 float beta, float* c, int ldc) {
  cblas_sgemm(CblasRowMajor, CblasNoTrans, tb, m, n, k, 1.0f, a, lda, b, ldb, beta, c, ldc);
}

constexpr double kEps = 1e-12;  // F.normalize's eps, as HardVlad

// Patches of one image in exactly the same regions and of the same cluster form an atom: every block V_sk
// is a sum of whole atoms, so an atom's residuals are summed once and projected once (A x D x d instead of
// N x D x d; SAM's masks and order-o expansion leave a few hundred atoms of ~1,500 patches). Patches in no
// region are left out: they add to no block.
struct Atoms {
  std::vector<int> label;   // [A], ascending
  std::vector<int> member;  // [A]: one of its patches (the atom's region membership)
  std::vector<int> offset;  // [A + 1] into patches
  std::vector<int> patches; // atom by atom, ascending within one
};

Atoms FindAtoms(const AssignedFeatures& a, const RegionSet& regions) {
  const int N = a.num_patches, S = regions.rows(), W = (S + 63) / 64;
  // Each patch's column of the region matrix, as W words.
  std::vector<uint64_t> col(static_cast<size_t>(N) * W, 0);
  for (int s = 0; s < S; ++s) {
    const uint64_t* row = regions.Row(s);
    for (int w = 0; w < regions.words_per_row(); ++w)
      for (uint64_t bits = row[w]; bits != 0; bits &= bits - 1) {
        const int p = w * 64 + std::countr_zero(bits);
        col[static_cast<size_t>(p) * W + s / 64] |= uint64_t{1} << (s % 64);
      }
  }
  std::vector<int> order;
  for (int p = 0; p < N; ++p)
    if (std::any_of(col.begin() + int64_t{p} * W, col.begin() + int64_t{p + 1} * W, [](uint64_t x) { return x; }))
      order.push_back(p);
  auto key_less = [&](int p, int q) {
    if (a.labels[p] != a.labels[q]) return a.labels[p] < a.labels[q];
    return std::lexicographical_compare(col.begin() + int64_t{p} * W, col.begin() + int64_t{p + 1} * W,
                                        col.begin() + int64_t{q} * W, col.begin() + int64_t{q + 1} * W);
  };
  std::stable_sort(order.begin(), order.end(), key_less);  // stable: ascending patches within an atom
  Atoms at;
  at.patches = order;
  for (size_t j = 0; j < order.size(); ++j) {
    if (j == 0 || key_less(order[j - 1], order[j])) {
      at.label.push_back(a.labels[order[j]]);
      at.member.push_back(order[j]);
      at.offset.push_back(static_cast<int>(j));
    }
  }
  at.offset.push_back(static_cast<int>(order.size()));
  return at;
}

// The atoms of each cluster of every image of a group, and where each (image, cluster) block starts among
// the rows of its cluster: cluster k's rows are image 0's atoms of cluster k, then image 1's, ...
struct GroupLayout {
  std::vector<Atoms> atoms;               // [image]
  std::vector<std::vector<int>> members;  // [image * C + k]: atom indices of the image, ascending
  std::vector<int64_t> start;             // [image * C + k]
  std::vector<int64_t> rows;              // [k]
};

GroupLayout Layout(const std::vector<FactorisedVladInput>& images, int C, int D) {
  GroupLayout g;
  g.members.resize(images.size() * C);
  g.start.resize(images.size() * C);
  g.rows.assign(C, 0);
  for (size_t i = 0; i < images.size(); ++i) {
    const FactorisedVladInput& in = images[i];
    if (!in.assigned || !in.regions) Throw("FactorisedVladProjector: image {} of the group has no input", i);
    const AssignedFeatures& a = *in.assigned;
    if (a.num_clusters != C || a.dim != D)
      Throw("FactorisedVladProjector: image {} has C = {}, D = {}, the projector expects C = {}, D = {}", i,
            a.num_clusters, a.dim, C, D);
    if (in.regions->cols() != a.num_patches)
      Throw("FactorisedVladProjector: image {}: regions have {} columns but the feature grid has {} patches", i,
            in.regions->cols(), a.num_patches);
    g.atoms.push_back(FindAtoms(a, *in.regions));
    const Atoms& at = g.atoms.back();
    for (size_t j = 0; j < at.label.size(); ++j) g.members[i * C + at.label[j]].push_back(static_cast<int>(j));
  }
  for (int k = 0; k < C; ++k)
    for (size_t i = 0; i < images.size(); ++i) {
      g.start[i * C + k] = g.rows[k];
      g.rows[k] += static_cast<int64_t>(g.members[i * C + k].size());
    }
  return g;
}

// Row j of dst: the sum of atom j's residual rows, accumulated in float64 (a single patch is copied).
template <typename T>
void SumAtoms(const Atoms& at, const std::vector<int>& ids, const float* res, int D, T* dst) {
  std::vector<double> acc(static_cast<size_t>(D));
  for (size_t j = 0; j < ids.size(); ++j) {
    const int b = at.offset[ids[j]], e = at.offset[ids[j] + 1];
    T* out = dst + static_cast<int64_t>(j) * D;
    if (e - b == 1) {
      std::copy_n(res + static_cast<int64_t>(at.patches[b]) * D, D, out);
      continue;
    }
    std::fill(acc.begin(), acc.end(), 0.0);
    for (int t = b; t < e; ++t) {
      const float* r = res + static_cast<int64_t>(at.patches[t]) * D;
      for (int d = 0; d < D; ++d) acc[d] += r[d];
    }
    std::copy(acc.begin(), acc.end(), out);
  }
}

}  // namespace

FactorisedVladProjector::FactorisedVladProjector(const PcaModel& model, int num_clusters, int dim,
                                                 PcaPrecision precision)
    : model_(&model), num_clusters_(num_clusters), dim_(dim), precision_(precision) {
  model.Check();
  if (num_clusters < 1 || dim < 1 || model.dim != static_cast<int64_t>(num_clusters) * dim)
    Throw("FactorisedVladProjector: the PCA model expects {}-dimensional descriptors, but the hard VLAD gives "
          "C*D = {}*{} = {}",
          model.dim, num_clusters, dim, static_cast<int64_t>(num_clusters) * dim);
  const int64_t k = model.n_components, v = model.dim;
  if (precision == PcaPrecision::kFloat64) components64_.assign(model.components.begin(), model.components.end());
  mean_proj_.assign(static_cast<size_t>(k), 0.0);
  scale_.resize(static_cast<size_t>(k));
  for (int64_t c = 0; c < k; ++c) {
    const float* w = model.components.data() + c * v;
    double s = 0;
    for (int64_t j = 0; j < v; ++j) s += static_cast<double>(model.mean[j]) * static_cast<double>(w[j]);
    mean_proj_[c] = s;
    scale_[c] = model.whiten ? double{std::sqrt(model.explained_variance[c])} : 1.0;
  }
}

int64_t FactorisedVladProjector::CountAtoms(const AssignedFeatures& assigned, const RegionSet& regions) {
  return static_cast<int64_t>(FindAtoms(assigned, regions).label.size());
}

double FactorisedVladProjector::Flops(int64_t atoms, int64_t regions, int dim, int num_clusters,
                                      int64_t components) {
  const double n = static_cast<double>(atoms);
  return 2.0 * n * dim * components                 // per-atom projected residuals
         + 2.0 * n * n / num_clusters * dim         // Gram matrices (balanced clusters)
         + 2.0 * static_cast<double>(regions) * n * components;  // regions x projected residuals
}

void FactorisedVladProjector::Apply(const std::vector<FactorisedVladInput>& images, const std::vector<float*>& out,
                                    bool l2_normalize) const {
  if (out.size() != images.size())
    Throw("FactorisedVladProjector: {} images but {} output buffers", images.size(), out.size());
  if (precision_ == PcaPrecision::kFloat64)
    ApplyImpl(components64_.data(), images, out, l2_normalize);
  else
    ApplyImpl(model_->components.data(), images, out, l2_normalize);
}

template <typename T>
void FactorisedVladProjector::ApplyImpl(const T* w, const std::vector<FactorisedVladInput>& images,
                                        const std::vector<float*>& out, bool l2_normalize) const {
  const int C = num_clusters_, D = dim_, K = static_cast<int>(out_dim()), V = static_cast<int>(model_->dim);
  const GroupLayout g = Layout(images, C, D);
  ScopedBlasThreads blas(1);
  // Per cluster: the residuals of its patches (all images), their projections P = R W_k^T and, per image,
  // the Gram matrix R_ik R_ik^T.
  std::vector<std::vector<T>> proj(C), gram(images.size() * C);
  std::vector<T> r;
  for (int k = 0; k < C; ++k) {
    if (g.rows[k] == 0) continue;
    r.resize(static_cast<size_t>(g.rows[k]) * D);
    for (size_t i = 0; i < images.size(); ++i)
      SumAtoms(g.atoms[i], g.members[i * C + k], images[i].assigned->residuals.data(), D,
               r.data() + g.start[i * C + k] * D);
    proj[k].resize(static_cast<size_t>(g.rows[k]) * K);
    Gemm(CblasTrans, static_cast<int>(g.rows[k]), K, D, r.data(), D, w + static_cast<int64_t>(k) * D, V, T(0),
         proj[k].data(), K);
    for (size_t i = 0; i < images.size(); ++i) {
      const int n = static_cast<int>(g.members[i * C + k].size());
      if (n == 0) continue;
      const T* ri = r.data() + g.start[i * C + k] * D;
      gram[i * C + k].resize(static_cast<size_t>(n) * n);
      Gemm(CblasTrans, n, n, D, ri, D, ri, D, T(0), gram[i * C + k].data(), n);
    }
  }
  for (size_t i = 0; i < images.size(); ++i) {
    const RegionSet& regions = *images[i].regions;
    const int S = regions.rows();
    if (S == 0) continue;
    // Indicators b_sk, block norms |V_sk| = sqrt(b^T G b), the coefficients a_sk / Z_s.
    std::vector<std::vector<T>> b(C);
    std::vector<double> norm(static_cast<size_t>(S) * C, 0.0);
    for (int k = 0; k < C; ++k) {
      const std::vector<int>& m = g.members[i * C + k];
      const int n = static_cast<int>(m.size());
      if (n == 0) continue;
      b[k].assign(static_cast<size_t>(S) * n, T(0));
      const T* gk = gram[i * C + k].data();
      for (int s = 0; s < S; ++s) {
        T* bs = b[k].data() + static_cast<int64_t>(s) * n;
        for (int j = 0; j < n; ++j) bs[j] = regions.Get(s, g.atoms[i].member[m[j]]) ? T(1) : T(0);
        double q = 0;
        for (int j = 0; j < n; ++j) {
          if (bs[j] == T(0)) continue;
          const T* row = gk + static_cast<int64_t>(j) * n;
          double acc = 0;
          for (int t = 0; t < n; ++t) acc += static_cast<double>(row[t]) * static_cast<double>(bs[t]);
          q += acc;
        }
        norm[static_cast<size_t>(s) * C + k] = std::sqrt(std::max(q, 0.0));
      }
    }
    std::vector<T> y(static_cast<size_t>(S) * K, T(0)), a;
    std::vector<double> coef(static_cast<size_t>(S) * C, 0.0);
    for (int s = 0; s < S; ++s) {
      double t2 = 0;
      for (int k = 0; k < C; ++k) {
        const double nk = norm[static_cast<size_t>(s) * C + k];
        const double t = nk / std::max(nk, kEps);  // |intra-normalised block| (1, or 0 for an empty block)
        t2 += t * t;
      }
      const double z = std::max(std::sqrt(t2), kEps);
      for (int k = 0; k < C; ++k)
        coef[static_cast<size_t>(s) * C + k] = 1.0 / (std::max(norm[static_cast<size_t>(s) * C + k], kEps) * z);
    }
    // y = sum_k diag(coef_k) B_k P_ik.
    for (int k = 0; k < C; ++k) {
      const int n = static_cast<int>(g.members[i * C + k].size());
      if (n == 0) continue;
      a.resize(static_cast<size_t>(S) * n);
      for (int s = 0; s < S; ++s) {
        const T c = static_cast<T>(coef[static_cast<size_t>(s) * C + k]);
        for (int j = 0; j < n; ++j) a[static_cast<size_t>(s) * n + j] = b[k][static_cast<size_t>(s) * n + j] * c;
      }
      Gemm(CblasNoTrans, S, K, n, a.data(), n, proj[k].data() + g.start[i * C + k] * K, K, T(1), y.data(), K);
    }
    // Centring (x W^T - mean_ W^T), whitening and the row norm in float64; one rounding to float32.
    std::vector<double> yi(static_cast<size_t>(K));
    for (int s = 0; s < S; ++s) {
      double ss = 0;
      for (int c = 0; c < K; ++c) {
        yi[c] = (static_cast<double>(y[static_cast<size_t>(s) * K + c]) - mean_proj_[c]) / scale_[c];
        ss += yi[c] * yi[c];
      }
      const double nrm = l2_normalize ? std::sqrt(ss) : 0.0;
      float* o = out[i] + static_cast<int64_t>(s) * K;
      for (int c = 0; c < K; ++c) o[c] = static_cast<float>(nrm > 0 ? yi[c] / nrm : yi[c]);
    }
  }
}

}  // namespace vpr
