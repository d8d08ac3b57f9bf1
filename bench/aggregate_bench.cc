// Benchmark (b), not a test: per-image order-o SuperSegment VLAD + PCA on the Pitts30K-shaped synthetic
// preset (640x480, 34x45 grid, ~87 masks at 320x240), D = 1536, 1024 components. Prints ms per image (one
// thread, and the throughput of all threads) and the ratio to the lower bound given by the image's dense
// matrix products (assignment, VLAD, PCA) at the sgemm rate measured in the same run.
#include <cblas.h>
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include "aggregate/pca.h"
#include "aggregate/vlad.h"
#include "experiment/describe.h"
#include "synth/synth.h"
#include "util/blas.h"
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
  bool mmap_threshold = false;
  app.add_flag("--keep-heap", mmap_threshold, "mallopt: serve large blocks from the heap (no per-image page faults)");
  CLI11_PARSE(app, argc, argv);
  if (mmap_threshold) {
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
  }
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

  vpr::PipelineConfig cfg;
  cfg.regions.order = order;
  cfg.pca.components = components;
  const vpr::GridMapping grid(so.width, so.height, so.SamWidth(), so.SamHeight());
  const vpr::ImageDescriber describer(cfg, grid, vocab, &pca);
  const vpr::PcaProjector projector(pca, vpr::PcaPrecision::kFloat32, 1);

  // Stage times on one thread (BLAS single-threaded), best of reps.
  const vpr::ScopedBlasThreads one(1);
  double t_regions = 1e30, t_assign = 1e30, t_vlad = 1e30, t_pca = 1e30, t_total1 = 1e30;
  double flops = 0;
  int64_t segments = 0;
  for (int r = 0; r < reps; ++r) {
    double a = 0, b = 0, c = 0, d = 0;
    flops = 0;
    segments = 0;
    for (size_t i = 0; i < names.size(); ++i) {
      auto t = Clock::now();
      const vpr::RegionSet R = describer.Regions(masks[i]);
      a += Since(t);
      t = Clock::now();
      const vpr::AssignedFeatures af = vpr::AssignFeatures(feats[i], vocab);
      b += Since(t);
      t = Clock::now();
      const std::vector<double> v = vpr::HardVlad(af, R);
      c += Since(t);
      std::vector<float> out(size_t(R.rows()) * components);
      t = Clock::now();
      projector.Apply(v.data(), R.rows(), out.data(), true);
      d += Since(t);
      const double S = R.rows(), N = af.num_patches;
      flops += 2 * N * dim * vocab.num_clusters + 2 * S * N * dim + 2 * S * double(V) * components;
      segments += R.rows();
    }
    t_regions = std::min(t_regions, a);
    t_assign = std::min(t_assign, b);
    t_vlad = std::min(t_vlad, c);
    t_pca = std::min(t_pca, d);
    t_total1 = std::min(t_total1, a + b + c + d);
  }
  const double n = names.size();
  // Whole Describe() per image on all threads (one image per thread, BLAS single-threaded).
  double t_par = 1e30;
  for (int r = 0; r < reps; ++r) {
    const auto t = Clock::now();
    vpr::ParallelFor(names.size(), threads, [&](size_t i, int) { (void)describer.Describe(masks[i], feats[i], false); });
    t_par = std::min(t_par, Since(t));
  }
  const double rate1 = SgemmRate(256, 1024, 8192, 1, 3);
  const double rateT = SgemmRate(1024, 1024, 8192, threads, 3);
  const double pca_rate = 2.0 * double(segments) * V * components / t_pca / 1e9;

  std::printf("\n%zu images, %.1f SuperSegments per image, VLAD dim C*D = %lld, PCA %d components, order %d\n",
              names.size(), segments / n, (long long)V, components, order);
  std::printf("OpenBLAS core: %s\n", vpr::BlasCoreName().c_str());
  std::printf("sgemm rate (measured now): 1 thread %.1f GFLOP/s, %d threads %.1f GFLOP/s\n", rate1, threads, rateT);
  std::printf("HDF5 read (masks + features):    %8.2f ms/image (not part of the bound)\n", read_ms);
  std::printf("regions (Delaunay, order, grid): %8.2f ms/image\n", 1000 * t_regions / n);
  std::printf("assignment (sgemm N x D x C):    %8.2f ms/image\n", 1000 * t_assign / n);
  std::printf("hard VLAD (dgemm per cluster):   %8.2f ms/image\n", 1000 * t_vlad / n);
  std::printf("PCA + L2 (sgemm S x CD x k):     %8.2f ms/image (%.1f GFLOP/s)\n", 1000 * t_pca / n, pca_rate);
  const double lb1 = flops / (rate1 * 1e9);
  std::printf("one thread:  %8.2f ms/image; lower bound %.2f ms/image (%.2f GFLOP per image at %.1f GFLOP/s); ratio %.2f\n",
              1000 * t_total1 / n, 1000 * lb1 / n, flops / n / 1e9, rate1, t_total1 / lb1);
  const double lbT = flops / (rateT * 1e9);
  std::printf("%d threads:  %8.2f ms/image throughput; lower bound %.2f ms/image at %.1f GFLOP/s; ratio %.2f\n",
              threads, 1000 * t_par / n, 1000 * lbT / n, rateT, t_par / lbT);
  if (data.empty()) vpr::fs::remove_all(dir);
  return 0;
}
