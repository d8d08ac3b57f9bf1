// Benchmark, not a test: per-image cost of every aggregation of issue 6 (aggregate/vlad.h, soft_vlad.h,
// pooling.h, sap_mask.h) at Pitts30K-like shapes: D = 1536, grid 34 x 45 (N = 1530), image 640 x 480
// (sap-mask averages at 630 x 476), SAM masks 320 x 240, ~83 SuperSegments of order-3-like size (each the OR
// of ~10 of 83 base masks).
// For each aggregation: best-of-reps ms per image on one thread, and the ratio to the lower bound given by its
// dense matrix product(s) at the dgemm rate measured in the same run and shape (ratio 1 = pure GEMM time).
// Random data: timings do not depend on the values.
#include <cblas.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>

#include "aggregate/pooling.h"
#include "aggregate/sap_mask.h"
#include "aggregate/soft_vlad.h"
#include "aggregate/vlad.h"
#include "segments/grid.h"
#include "util/blas.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double Best(int reps, const std::function<void()>& f) {
  double best = 1e30;
  for (int r = 0; r <= reps; ++r) {  // the first run warms up
    const auto t = Clock::now();
    f();
    if (r > 0) best = std::min(best, Since(t));
  }
  return best;
}

// GFLOP/s of an M x N x K dgemm (row-major, no transposes), best of reps.
double DgemmRate(int M, int N, int K, int reps) {
  std::vector<double> A(size_t(M) * K, 0.5), B(size_t(K) * N, 0.25), C(size_t(M) * N);
  const double s = Best(reps, [&] {
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, M, N, K, 1.0, A.data(), K, B.data(), N, 0.0, C.data(), N);
  });
  return 2.0 * M * N * K / s / 1e9;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_aggregate_variants: per-image cost of each aggregation vs its GEMM bound"};
  int dim = 1536, grid_h = 34, grid_w = 45, regions = 83, neighbours = 10, reps = 3, clusters = 32;
  app.add_option("--dim", dim, "Feature dimension D")->capture_default_str();
  app.add_option("--grid-h", grid_h, "Feature grid rows")->capture_default_str();
  app.add_option("--grid-w", grid_w, "Feature grid columns")->capture_default_str();
  app.add_option("--regions", regions, "SuperSegments (= base masks) per image")->capture_default_str();
  app.add_option("--neighbours", neighbours, "Base masks OR-ed into each SuperSegment")->capture_default_str();
  app.add_option("--reps", reps, "Repetitions, best taken")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  vpr::ScopedBlasThreads one(1);
  // The image as the caches describe it (640 x 480 for Pitts30K: grid 34 x 45), SAM at half that size (SPEC 1.1).
  const int N = grid_h * grid_w, S = regions, C = clusters, W = 14 * grid_w + 10, H = 14 * grid_h + 4;
  const int sam_w = W / 2, sam_h = H / 2;
  std::mt19937 rng(1);
  std::normal_distribution<float> n01;
  vpr::FeatureGrid grid{"bench", grid_h, grid_w, dim, std::vector<float>(size_t(N) * dim)};
  for (auto& x : grid.data) x = n01(rng);
  std::vector<float> centres(size_t(C) * dim);
  for (auto& x : centres) x = 0.7f * n01(rng);
  const vpr::Vocabulary vocab = vpr::Vocabulary::FromCenters(centres, C, dim);
  // Base masks: a Voronoi partition of the SAM image around S random seeds; SuperSegment s = s and its
  // `neighbours` nearest seeds.
  std::uniform_real_distribution<double> ux(0, sam_w), uy(0, sam_h);
  std::vector<std::pair<double, double>> seeds(S);
  for (auto& p : seeds) p = {ux(rng), uy(rng)};
  vpr::ImageMasks masks;
  masks.image = "bench";
  masks.width = sam_w;
  masks.height = sam_h;
  masks.bits.assign(size_t(S) * sam_w * sam_h, 0);
  for (int s = 0; s < S; ++s) masks.keys.push_back(std::to_string(s));
  for (int y = 0; y < sam_h; ++y)
    for (int x = 0; x < sam_w; ++x) {
      int best = 0;
      double bd = 1e30;
      for (int s = 0; s < S; ++s) {
        const double d = (seeds[s].first - x) * (seeds[s].first - x) + (seeds[s].second - y) * (seeds[s].second - y);
        if (d < bd) bd = d, best = s;
      }
      masks.bits[size_t(best) * sam_w * sam_h + size_t(y) * sam_w + x] = 1;
    }
  vpr::BoolMatrix B(S);
  for (int s = 0; s < S; ++s) {
    std::vector<std::pair<double, int>> d;
    for (int u = 0; u < S; ++u)
      d.push_back({(seeds[s].first - seeds[u].first) * (seeds[s].first - seeds[u].first) +
                       (seeds[s].second - seeds[u].second) * (seeds[s].second - seeds[u].second), u});
    std::sort(d.begin(), d.end());
    for (int j = 0; j <= neighbours && j < S; ++j) B.at(s, d[j].second) = 1;
  }
  const vpr::GridMapping mapping(W, H, sam_w, sam_h);
  const vpr::RegionSet R = vpr::ExpandRegions(B, mapping.MasksToGrid(masks));
  double cover = 0;
  for (int s = 0; s < S; ++s) cover += double(R.RowCount(s)) / N;
  std::printf("shapes: D = %d, grid %dx%d (N = %d), image %dx%d, SAM %dx%d, %d SuperSegments covering %.1f%% of the "
              "grid on average, C = %d; 1 BLAS thread, best of %d\n",
              dim, grid_h, grid_w, N, W, H, sam_w, sam_h, S, 100 * cover / S, C, reps);

  const double rate_s = DgemmRate(S, dim, N, reps);        // (S x N) (N x D): sap, gem, sap-mask, hard VLAD
  const double rate_soft = DgemmRate(32 * C, dim, N, reps);  // one chunk of soft VLAD's stacked product
  const double rate_assign = DgemmRate(N, C, dim, reps);   // assignment (N x D) (D x C)
  std::printf("dgemm rate in this run: %.1f GFLOP/s at %dx%dx%d, %.1f at %dx%dx%d, %.1f at %dx%dx%d\n\n", rate_s, S,
              dim, N, rate_soft, 32 * C, dim, N, rate_assign, N, C, dim);
  const double f_pool = 2.0 * S * N * dim, f_assign = 2.0 * N * C * dim, f_soft = 2.0 * S * C * N * dim;
  std::printf("%-28s %12s %14s %10s\n", "aggregation", "ms/image", "GEMM bound ms", "ratio");
  auto report = [&](const char* name, double seconds, double bound_seconds) {
    std::printf("%-28s %12.2f %14.2f %10.2f\n", name, 1e3 * seconds, 1e3 * bound_seconds, seconds / bound_seconds);
  };
  std::vector<double> out;
  {
    const double t = Best(reps, [&] { out = vpr::HardVlad(vpr::AssignFeatures(grid, vocab), R); });
    report("vlad-hard (assign + VLAD)", t, f_pool / rate_s / 1e9 + f_assign / rate_assign / 1e9);
  }
  {
    const std::vector<float> f = vpr::NormalizedPatchFeatures(grid);
    for (auto def : {vpr::SoftVladDefinition::kAnyLoc, vpr::SoftVladDefinition::kNetVlad}) {
      const double t = Best(reps, [&] { out = vpr::SoftVlad(f, vocab, R, {1.0, def}); });
      report(def == vpr::SoftVladDefinition::kAnyLoc ? "vlad-soft anyloc T=1" : "vlad-soft netvlad T=1", t,
             f_soft / rate_soft / 1e9 + f_assign / rate_assign / 1e9);
    }
    const double t_sap = Best(reps, [&] { out = vpr::SegmentAveragePool(vpr::NormalizedPatchFeatures(grid), dim, R); });
    report("sap (grid)", t_sap, f_pool / rate_s / 1e9);
    const double t_gem = Best(reps, [&] { out = vpr::GemPool(vpr::NormalizedPatchFeatures(grid), dim, R, {}); });
    report("gem p=3", t_gem, f_pool / rate_s / 1e9);
    const double t_gap = Best(reps, [&] { out = vpr::GlobalAveragePool(vpr::NormalizedPatchFeatures(grid), dim); });
    report("gap", t_gap, 2.0 * N * dim / rate_s / 1e9);
  }
  {
    const double t = Best(reps, [&] { out = vpr::SapMask(grid, masks, B); });
    report("sap-mask (14h x 14w pixels)", t, f_pool / rate_s / 1e9);
  }
  std::printf("\n(the machine may be shared: compare ratios, not absolute times, across runs)\n");
  return out.empty() ? 1 : 0;
}
