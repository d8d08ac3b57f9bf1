#include "aggregate/sap_mask.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>

#include "segments/grid.h"
#include "util/error.h"

namespace vpr {
namespace {

struct Sizes {
  int h, w, D, H, W, Hs, Ws, S;
};

Sizes CheckInputs(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
                  const SapMaskOptions& options) {
  if (options.patch < 1) ThrowConfig("sap-mask: patch size {} must be >= 1", options.patch);
  VPR_CHECK(expansion.n == static_cast<int>(masks.count()),
            "sap-mask on image '{}': the expansion matrix is {}x{} but the image has {} masks", masks.image,
            expansion.n, expansion.n, masks.count());
  VPR_CHECK(grid.h > 0 && grid.w > 0 && grid.dim > 0, "sap-mask on image '{}': empty feature grid {}x{}x{}",
            grid.image, grid.h, grid.w, grid.dim);
  if (masks.count() > 0 && (masks.height <= 0 || masks.width <= 0))
    ThrowInput("masks of image '{}' are {}x{}: expected a positive size", masks.image, masks.height, masks.width);
  return {grid.h, grid.w, grid.dim, grid.h * options.patch, grid.w * options.patch, masks.height, masks.width,
          static_cast<int>(masks.count())};
}

// Row s: the OR of the base masks of region s at SAM resolution, one byte per pixel.
std::vector<uint8_t> RegionMasksAtSam(const ImageMasks& masks, const BoolMatrix& expansion) {
  const size_t P = static_cast<size_t>(masks.height) * masks.width;
  const int S = static_cast<int>(masks.count());
  std::vector<uint8_t> out(S * P, 0);
  for (int s = 0; s < S; ++s)
    for (int u = 0; u < S; ++u) {
      if (!expansion.at(s, u)) continue;
      const uint8_t* m = masks.mask(u);
      uint8_t* o = out.data() + s * P;
      for (size_t i = 0; i < P; ++i) o[i] |= m[i];
    }
  return out;
}

// Dot products of each grid feature with itself and its neighbours (dy, dx) in {(0,1), (1,-1), (1,0), (1,1)}.
class NeighbourGram {
 public:
  NeighbourGram(const double* G, int h, int w, int D) : w_(w), v_(static_cast<size_t>(h) * w * 5, 0.0) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double* a = G + (static_cast<size_t>(y) * w + x) * D;
        auto dot = [&](int yy, int xx) {
          if (yy >= h || xx < 0 || xx >= w) return 0.0;
          const double* b = G + (static_cast<size_t>(yy) * w + xx) * D;
          double s = 0;
          for (int d = 0; d < D; ++d) s += a[d] * b[d];
          return s;
        };
        double* e = v_.data() + (static_cast<size_t>(y) * w + x) * 5;
        e[0] = dot(y, x);
        e[1] = dot(y, x + 1);
        e[2] = dot(y + 1, x - 1);
        e[3] = dot(y + 1, x);
        e[4] = dot(y + 1, x + 1);
      }
  }
  // <g(ya, xa), g(yb, xb)> for grid points at most one row and one column apart.
  double operator()(int ya, int xa, int yb, int xb) const {
    if (yb < ya || (yb == ya && xb < xa)) {
      std::swap(ya, yb);
      std::swap(xa, xb);
    }
    const double* e = v_.data() + (static_cast<size_t>(ya) * w_ + xa) * 5;
    const int dy = yb - ya, dx = xb - xa;
    if (dy == 0) return dx == 0 ? e[0] : e[1];
    return e[3 + dx];
  }

 private:
  int w_;
  std::vector<double> v_;
};

// The contiguous output range [first, last] whose nearest source index is src, for each src (empty: first > last).
std::vector<std::pair<int, int>> NearestPreimages(int in_size, int out_size) {
  std::vector<std::pair<int, int>> r(in_size, {out_size, -1});
  for (int o = 0; o < out_size; ++o) {
    const int s = NearestSourceIndex(o, in_size, out_size);
    r[s].first = std::min(r[s].first, o);
    r[s].second = std::max(r[s].second, o);
  }
  return r;
}

}  // namespace

LinearTap AlignCornersTap(int dst, int in_size, int out_size) {
  LinearTap t;
  const float scale = out_size > 1 ? static_cast<float>(in_size - 1) / static_cast<float>(out_size - 1) : 0.0f;
  const float src = scale * static_cast<float>(dst);
  t.i0 = std::min(static_cast<int>(src), in_size - 1);
  t.i1 = t.i0 + (t.i0 < in_size - 1 ? 1 : 0);
  t.w1 = std::clamp(src - static_cast<float>(t.i0), 0.0f, 1.0f);
  return t;
}

void SapMask(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
             const SapMaskOptions& options, double* out) {
  const Sizes z = CheckInputs(grid, masks, expansion, options);
  const int N = z.h * z.w;
  std::fill(out, out + static_cast<size_t>(z.S) * z.D, 0.0);
  if (z.S == 0) return;
  const std::vector<double> G(grid.data.begin(), grid.data.end());
  const NeighbourGram gram(G.data(), z.h, z.w, z.D);
  const std::vector<uint8_t> region_bits = RegionMasksAtSam(masks, expansion);
  std::vector<LinearTap> ytap(z.H), xtap(z.W);
  for (int y = 0; y < z.H; ++y) ytap[y] = AlignCornersTap(y, z.h, z.H);
  for (int x = 0; x < z.W; ++x) xtap[x] = AlignCornersTap(x, z.w, z.W);
  const auto rows_of = NearestPreimages(z.Hs, z.H), cols_of = NearestPreimages(z.Ws, z.W);

  std::vector<double> K(static_cast<size_t>(z.S) * N, 0.0);
  std::vector<int64_t> count(z.S, 0);
  // Per SAM pixel of the current SAM row: the (grid index, weight) pairs of the pixels it covers (CSR).
  std::vector<int> offsets(z.Ws + 1);
  std::vector<std::pair<int, double>> entries;
  for (int r = 0; r < z.Hs; ++r) {
    const auto [y0, y1] = rows_of[r];
    if (y0 > y1) continue;
    entries.clear();
    for (int c = 0; c < z.Ws; ++c) {
      offsets[c] = static_cast<int>(entries.size());
      const auto [x0, x1] = cols_of[c];
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const LinearTap& ty = ytap[y];
          const LinearTap& tx = xtap[x];
          const int gy[4] = {ty.i0, ty.i0, ty.i1, ty.i1}, gx[4] = {tx.i0, tx.i1, tx.i0, tx.i1};
          const double wy = ty.w1, wx = tx.w1;
          const double b[4] = {(1 - wy) * (1 - wx), (1 - wy) * wx, wy * (1 - wx), wy * wx};
          double n2 = 0;
          for (int a = 0; a < 4; ++a)
            for (int e = 0; e < 4; ++e) n2 += b[a] * b[e] * gram(gy[a], gx[a], gy[e], gx[e]);
          const double inv = 1.0 / std::max(std::sqrt(std::max(n2, 0.0)), 1e-12);
          for (int a = 0; a < 4; ++a) {
            if (b[a] == 0) continue;
            const int idx = gy[a] * z.w + gx[a];
            auto it = std::find_if(entries.begin() + offsets[c], entries.end(),
                                   [&](const auto& p) { return p.first == idx; });
            if (it == entries.end())
              entries.emplace_back(idx, b[a] * inv);
            else
              it->second += b[a] * inv;
          }
        }
    }
    offsets[z.Ws] = static_cast<int>(entries.size());
    const int64_t rows_here = y1 - y0 + 1;
    for (int s = 0; s < z.S; ++s) {
      const uint8_t* bits = region_bits.data() + (static_cast<size_t>(s) * z.Hs + r) * z.Ws;
      double* ks = K.data() + static_cast<size_t>(s) * N;
      for (int c = 0; c < z.Ws; ++c) {
        if (!bits[c] || cols_of[c].first > cols_of[c].second) continue;
        count[s] += rows_here * (cols_of[c].second - cols_of[c].first + 1);
        for (int e = offsets[c]; e < offsets[c + 1]; ++e) ks[entries[e].first] += entries[e].second;
      }
    }
  }
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, z.S, z.D, N, 1.0, K.data(), N, G.data(), z.D, 0.0, out,
              z.D);
  for (int s = 0; s < z.S; ++s) {
    double* o = out + static_cast<size_t>(s) * z.D;
    if (count[s] == 0) {
      std::fill(o, o + z.D, 0.0);
      continue;
    }
    const double inv = 1.0 / static_cast<double>(count[s]);
    for (int d = 0; d < z.D; ++d) o[d] *= inv;
  }
}

std::vector<double> SapMask(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
                            const SapMaskOptions& options) {
  std::vector<double> out(masks.count() * static_cast<size_t>(grid.dim));
  SapMask(grid, masks, expansion, options, out.data());
  return out;
}

std::vector<double> SapMaskNaive(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
                                 const SapMaskOptions& options) {
  const Sizes z = CheckInputs(grid, masks, expansion, options);
  // Full-resolution normalised features [H, W, D], computed in float32 like torch.
  std::vector<float> U(static_cast<size_t>(z.H) * z.W * z.D);
  for (int y = 0; y < z.H; ++y)
    for (int x = 0; x < z.W; ++x) {
      const LinearTap ty = AlignCornersTap(y, z.h, z.H), tx = AlignCornersTap(x, z.w, z.W);
      float* u = U.data() + (static_cast<size_t>(y) * z.W + x) * z.D;
      double n2 = 0;
      for (int d = 0; d < z.D; ++d) {
        auto g = [&](int gy, int gx) { return static_cast<double>(grid.patch(static_cast<size_t>(gy) * z.w + gx)[d]); };
        const double v = (1 - ty.w1) * ((1 - tx.w1) * g(ty.i0, tx.i0) + tx.w1 * g(ty.i0, tx.i1)) +
                         ty.w1 * ((1 - tx.w1) * g(ty.i1, tx.i0) + tx.w1 * g(ty.i1, tx.i1));
        u[d] = static_cast<float>(v);
        n2 += v * v;
      }
      const double n = std::max(std::sqrt(n2), 1e-12);
      for (int d = 0; d < z.D; ++d) u[d] = static_cast<float>(u[d] / n);
    }
  std::vector<double> out(static_cast<size_t>(z.S) * z.D, 0.0);
  for (int s = 0; s < z.S; ++s) {
    int64_t n = 0;
    for (int y = 0; y < z.H; ++y)
      for (int x = 0; x < z.W; ++x) {
        const size_t src = static_cast<size_t>(NearestSourceIndex(y, z.Hs, z.H)) * z.Ws + NearestSourceIndex(x, z.Ws, z.W);
        bool on = false;
        for (int u = 0; u < z.S && !on; ++u) on = expansion.at(s, u) && masks.mask(u)[src];
        if (!on) continue;
        ++n;
        const float* f = U.data() + (static_cast<size_t>(y) * z.W + x) * z.D;
        for (int d = 0; d < z.D; ++d) out[static_cast<size_t>(s) * z.D + d] += f[d];
      }
    for (int d = 0; d < z.D && n > 0; ++d) out[static_cast<size_t>(s) * z.D + d] /= static_cast<double>(n);
  }
  return out;
}

}  // namespace vpr
