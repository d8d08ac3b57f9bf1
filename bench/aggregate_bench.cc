// Benchmark (b), not a test: per-image order-o SuperSegment VLAD + PCA on the Pitts30K-shaped synthetic
// preset (640x480, 34x45 grid, ~87 masks at 320x240), D = 1536, 1024 components. Prints ms per image (one
// thread, and the throughput of all threads) and the ratio to the lower bound given by the image's dense
// matrix products (assignment, VLAD, PCA) at the sgemm rate measured in the same run.
#include <cblas.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include "aggregate/pca.h"
#include "aggregate/vlad.h"
#include "describe/describer.h"
#include "synth/synth.h"
#include "util/blas.h"
#include "util/memory.h"
#include "util/thread_pool.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Best-of-reps GFLOP/s of an M x N x K sgemm with `threads` OpenBLAS threads.
double SgemmRate(int M, int N, int K, int threads, int reps) {
  std::vector<float> A(size_t(M) * K), B(size_t(K) * N), C(size_t(M) * N);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  for (auto& x : A) x = u(rng);
  for (auto& x : B) x = u(rng);
  vpr::ScopedBlasThreads scope(threads);
  double best = 1e30;
  for (int r = 0; r < reps + 1; ++r) {  // first repetition warms up
    const auto t = Clock::now();
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, M, N, K, 1.0f, A.data(), K, B.data(), K, 0.0f, C.data(), N);
    if (r > 0) best = std::min(best, Since(t));
  }
  return 2.0 * M * N * K / best / 1e9;
}

// Best-of-reps GFLOP/s of an M x N x K dgemm with `threads` OpenBLAS threads.
double DgemmRate(int M, int N, int K, int threads, int reps) {
  std::vector<double> A(size_t(M) * K, 0.5), B(size_t(K) * N, 0.25), C(size_t(M) * N);
  vpr::ScopedBlasThreads scope(threads);
  double best = 1e30;
  for (int r = 0; r < reps + 1; ++r) {
    const auto t = Clock::now();
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, M, N, K, 1.0, A.data(), K, B.data(), K, 0.0, C.data(), N);
    if (r > 0) best = std::min(best, Since(t));
  }
  return 2.0 * M * N * K / best / 1e9;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_aggregate: SuperSegment VLAD + PCA per image vs the sgemm lower bound"};
  int db = 8, dim = 1536, components = 1024, order = 3, threads = 0, reps = 2;
  std::string data;
  app.add_option("--db", db, "Images to describe (default 8)");
  app.add_option("--dim", dim, "Feature dimension D (default 1536)");
  app.add_option("--components", components, "PCA components (default 1024)");
  app.add_option("--order", order, "SuperSegment order (default 3)");
  app.add_option("--threads", threads, "Threads for the throughput run (default: all cores)");
  app.add_option("--reps", reps, "Repetitions, best taken (default 2)");
  app.add_option("--data", data, "Folder for the synthetic data (default: a temporary folder, removed at exit)");
  CLI11_PARSE(app, argc, argv);
  vpr::KeepFreedMemory();
  threads = vpr::ResolveThreads(threads);

  const vpr::fs::path dir = data.empty() ? vpr::fs::temp_directory_path() / "vprbench-bench-aggregate" : vpr::fs::path(data);
  vpr::synth::SynthOptions so = vpr::synth::SynthOptions::Preset("pitts30k");
  so.db = db;
  so.queries = 1;
  so.dim = dim;
  so.label_margin = 0;  // no redraws needed for timing
  std::printf("synthesising the pitts30k preset: %d images, D = %d ...\n", db, dim);
  const auto t_synth = Clock::now();
  const vpr::synth::SynthSummary sum = vpr::synth::WriteSynthDataset(so, dir);
  std::printf("  done in %.1f s: %.1f masks per image (%zu..%zu), grid %dx%d, SAM %dx%d\n", Since(t_synth),
              sum.mean_masks, sum.min_masks, sum.max_masks, so.GridH(), so.GridW(), so.SamHeight(), so.SamWidth());

  const vpr::Vocabulary vocab = vpr::Vocabulary::Load(sum.paths.vocabulary);
  const vpr::MaskCache mc(sum.paths.db_masks);
  const vpr::FeatureCache fc(sum.paths.db_features);
  const std::vector<std::string> names = mc.ImageNames();
  std::vector<vpr::ImageMasks> masks;
  std::vector<vpr::FeatureGrid> feats;
  const auto t_read = Clock::now();
  for (const auto& n : names) {
    masks.push_back(mc.Read(n, false, so.SamHeight(), so.SamWidth()));
    feats.push_back(fc.Read(n, so.GridH(), so.GridW(), dim));
  }
  const double read_ms = 1000 * Since(t_read) / names.size();

  // A random whitened PCA of the right shape: timing does not depend on the values.
  const int64_t V = int64_t(vocab.num_clusters) * dim;
  vpr::PcaModel pca;
  pca.n_components = components;
  pca.dim = V;
  pca.mean.assign(V, 0.0f);
  pca.components.resize(size_t(components) * V);
  vpr::GaussianStream g(7);
  for (auto& c : pca.components) c = static_cast<float>(g.Next() / std::sqrt(double(V)));
  pca.explained_variance.assign(components, 1.0f);
  pca.solver = "random";

  vpr::DescribeOptions cfg;
  cfg.regions.order = order;
  const vpr::GridMapping grid(so.width, so.height, so.SamWidth(), so.SamHeight());
  vpr::DescribeOptions cfg32 = cfg;
  cfg32.precision = vpr::PcaPrecision::kFloat32;
  const vpr::ImageDescriber d64(cfg, grid, &vocab, &pca, dim), d32(cfg32, grid, &vocab, &pca, dim);
  constexpr size_t kGroup = 4;  // as experiment/pipeline.cc: one PCA product per group of 4 images

  // Stage times on one thread (BLAS single-threaded), best of reps.
  const vpr::ScopedBlasThreads one(1);
  const double n = names.size();
  double t_regions = 1e30, t_assign = 1e30, t_vlad = 1e30, t_pca64 = 1e30, t_pca32 = 1e30;
  double flops = 0;
  int64_t segments = 0;
  for (int r = 0; r < reps; ++r) {
    double a = 0, b = 0, c = 0, p64 = 0, p32 = 0;
    flops = 0;
    segments = 0;
    for (size_t g0 = 0; g0 < names.size(); g0 += kGroup) {
      std::vector<vpr::ImageDescription> group;
      for (size_t i = g0; i < std::min(names.size(), g0 + kGroup); ++i) {
        auto t = Clock::now();
        const vpr::RegionSet R = d64.Regions(vpr::MasksInput(masks[i]));
        a += Since(t);
        t = Clock::now();
        const vpr::AssignedFeatures af = vpr::AssignFeatures(feats[i], vocab);
        b += Since(t);
        t = Clock::now();
        vpr::ImageDescription desc;
        desc.dim = components;
        desc.num_segments = R.rows();
        desc.raw = vpr::HardVlad(af, R);
        c += Since(t);
        const double S = R.rows(), N = af.num_patches;
        flops += 2 * N * dim * vocab.num_clusters + 2 * S * N * dim + 2 * S * double(V) * components;
        segments += R.rows();
        group.push_back(std::move(desc));
      }
      std::vector<vpr::ImageDescription*> ptrs;
      for (auto& x : group) ptrs.push_back(&x);
      auto t = Clock::now();
      d32.Project(ptrs, /*keep_raw=*/true);
      p32 += Since(t);
      t = Clock::now();
      d64.Project(ptrs);
      p64 += Since(t);
    }
    t_regions = std::min(t_regions, a);
    t_assign = std::min(t_assign, b);
    t_vlad = std::min(t_vlad, c);
    t_pca64 = std::min(t_pca64, p64);
    t_pca32 = std::min(t_pca32, p32);
  }
  // The pipeline's own path on all threads: one group of images per task, BLAS single-threaded.
  auto throughput = [&](const vpr::ImageDescriber& d) {
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
      const auto t = Clock::now();
      vpr::ParallelFor((names.size() + kGroup - 1) / kGroup, threads, [&](size_t g, int) {
        std::vector<vpr::ImageDescription> group;
        for (size_t i = g * kGroup; i < std::min(names.size(), (g + 1) * kGroup); ++i)
          group.push_back(d.DescribeRaw(vpr::MasksInput(masks[i]), feats[i], false));
        std::vector<vpr::ImageDescription*> ptrs;
        for (auto& x : group) ptrs.push_back(&x);
        d.Project(ptrs);
      });
      best = std::min(best, Since(t));
    }
    return best;
  };
  const double t_par64 = throughput(d64), t_par32 = throughput(d32);
  const double rate1 = SgemmRate(256, 1024, 8192, 1, 3);
  const double rateT = SgemmRate(1024, 1024, 8192, threads, 3);
  const double pca_flops = 2.0 * double(segments) * V * components;
  const double drate1 = DgemmRate(256, 1024, 8192, 1, 3), drateT = DgemmRate(1024, 1024, 8192, threads, 3);

  std::printf("\n%zu images, %.1f SuperSegments per image, VLAD dim C*D = %lld, PCA %d components, order %d\n",
              names.size(), segments / n, (long long)V, components, order);
  std::printf("OpenBLAS core: %s\n", vpr::BlasCoreName().c_str());
  std::printf("sgemm rate (measured now): 1 thread %.1f GFLOP/s, %d threads %.1f GFLOP/s\n", rate1, threads, rateT);
  std::printf("dgemm rate (measured now): 1 thread %.1f GFLOP/s, %d threads %.1f GFLOP/s\n", drate1, threads, drateT);
  std::printf("HDF5 read (masks + features):    %8.2f ms/image (not part of the bound)\n", read_ms);
  std::printf("regions (Delaunay, order, grid): %8.2f ms/image\n", 1000 * t_regions / n);
  std::printf("assignment (sgemm N x D x C):    %8.2f ms/image\n", 1000 * t_assign / n);
  std::printf("hard VLAD (dgemm per cluster):   %8.2f ms/image\n", 1000 * t_vlad / n);
  std::printf("PCA + L2, float64 (default):     %8.2f ms/image (%.1f GFLOP/s, groups of %zu images)\n",
              1000 * t_pca64 / n, pca_flops / t_pca64 / 1e9, kGroup);
  std::printf("PCA + L2, float32:               %8.2f ms/image (%.1f GFLOP/s)\n", 1000 * t_pca32 / n,
              pca_flops / t_pca32 / 1e9);
  const double lb1 = flops / (rate1 * 1e9), lbT = flops / (rateT * 1e9);
  const double base1 = t_regions + t_assign + t_vlad;
  std::printf("lower bound: %.2f GFLOP per image of dense products -> %.2f ms/image at %.1f GFLOP/s (1 thread), "
              "%.2f ms/image at %.1f GFLOP/s (%d threads)\n",
              flops / n / 1e9, 1000 * lb1 / n, rate1, 1000 * lbT / n, rateT, threads);
  std::printf("one thread,  float64 PCA: %8.2f ms/image, ratio to the bound %.2f\n", 1000 * (base1 + t_pca64) / n,
              (base1 + t_pca64) / lb1);
  std::printf("one thread,  float32 PCA: %8.2f ms/image, ratio to the bound %.2f\n", 1000 * (base1 + t_pca32) / n,
              (base1 + t_pca32) / lb1);
  std::printf("%d threads, float64 PCA: %8.2f ms/image throughput, ratio to the bound %.2f\n", threads,
              1000 * t_par64 / n, t_par64 / lbT);
  // float64 arithmetic runs at the dgemm rate: the same products with the PCA at that rate.
  const double lb64 = (flops - pca_flops) / (rateT * 1e9) + pca_flops / (drateT * 1e9);
  std::printf("%d threads, float64 PCA vs its bound with the PCA at the dgemm rate (%.2f ms/image): ratio %.2f\n",
              threads, 1000 * lb64 / n, t_par64 / lb64);
  std::printf("%d threads, float32 PCA: %8.2f ms/image throughput, ratio to the bound %.2f\n", threads,
              1000 * t_par32 / n, t_par32 / lbT);
  if (data.empty()) vpr::fs::remove_all(dir);
  return 0;
}
