// bench_scale (issue 8), not a test: every stage of a Pitts30K cell (10,000 database and 6,816 query images,
// about 871K / 592K SuperSegments, D = 1536, C = 32, PCA 49,152 -> 1,024, order 3) measured on this machine
// at Pitts30K shapes, per image or per query, next to its bound (sgemm / dgemm rates and memcpy bandwidth
// measured in the same run) and the ratio; then the full cell projected from the measured rates. The last
// line reads `projected Pitts30K cell: X min (approximate index), Y min (exact search)`.
//
// Synthetic data only, under --data (default /tmp/vprbench-bench-scale, removed at exit): the pitts30k synth
// preset for the per-image stages, and descriptors drawn like whitened, L2-normalised SegVLAD descriptors
// (places of ~40 segments, identity covariance) for index build and search. --quick uses small samples
// (< 2 minutes); the default sizes take tens of minutes. Every stage prints a line when it starts and
// long loops print progress at least every 10 s. --search-only measures only the search stage (exact search
// and the indexes, --index to choose them, --recall-queries to search only the first queries exactly).
// The last stage (--end-to-end: only it) runs the pipeline itself (RunPipeline) on a synthesised `small`-preset
// dataset with exact search and with each approximate index and prints image-level Recall@K side by side.
// --cell-memory SPEC runs only the full cell's two largest phases in one process and prints the peak RSS.
#include <cblas.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <optional>
#include <random>

#include "aggregate/pca.h"
#include "aggregate/vlad.h"
#include "aggregate/vlad_pca.h"
#include "datasets/dataset.h"
#include "describe/describer.h"
#include "describe/pca_sample.h"
#include "experiment/pipeline.h"
#include "rank/rank.h"
#include "search/index.h"
#include "search/ivf_index.h"
#include "synth/synth.h"
#include "util/blas.h"
#include "util/memory.h"
#include "util/prefetch.h"
#include "util/progress.h"
#include "util/thread_pool.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
const Clock::time_point kStart = Clock::now();

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

template <typename... A>
void Say(const char* fmt, A... a) {
  std::printf("[%7.1f s] ", Since(kStart));
  std::printf(fmt, a...);
  std::printf("\n");
  std::fflush(stdout);
}

// A Pitts30K cell (paper): images, SuperSegments, dimensions.
constexpr double kDbImages = 10000, kQueryImages = 6816, kDbSegments = 871000, kQuerySegments = 592000;
constexpr int kDim = 1536, kClusters = 32, kComponents = 1024, kSearchK = 50;
constexpr double kFitSamples = 50000, kFitDim = double(kClusters) * kDim;

struct Rates {
  double sgemm1 = 0, sgemm = 0, dgemm1 = 0, dgemm = 0, memcpy_gbs = 0;  // GFLOP/s; GB/s
  int threads = 1;
};

template <typename T>
double GemmRate(int m, int n, int k, int threads) {
  std::vector<T> a(size_t(m) * k, T(0.5)), b(size_t(k) * n, T(0.25)), c(size_t(m) * n);
  vpr::ScopedBlasThreads scope(threads);
  double best = 1e30;
  for (int r = 0; r < 4; ++r) {  // the first repetition warms up
    const auto t = Clock::now();
    if constexpr (std::is_same_v<T, float>)
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, m, n, k, 1.0f, a.data(), k, b.data(), k, 0.0f, c.data(), n);
    else
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, m, n, k, 1.0, a.data(), k, b.data(), k, 0.0, c.data(), n);
    if (r > 0) best = std::min(best, Since(t));
  }
  return 2.0 * m * n * k / best / 1e9;
}

double MemcpyRate() {
  const size_t bytes = size_t{256} << 20;
  std::vector<char> a(bytes, 1), b(bytes, 0);
  double best = 1e30;
  for (int r = 0; r < 4; ++r) {
    const auto t = Clock::now();
    std::memcpy(b.data(), a.data(), bytes);
    if (r > 0) best = std::min(best, Since(t));
  }
  return bytes / best / 1e9;
}

Rates MeasureRates(int threads) {
  Say("measuring sgemm / dgemm rates and memcpy bandwidth");
  Rates r;
  r.threads = threads;
  r.sgemm1 = GemmRate<float>(512, 1024, 2048, 1);
  r.sgemm = GemmRate<float>(1024, 1024, 2048, threads);
  r.dgemm1 = GemmRate<double>(512, 1024, 2048, 1);
  r.dgemm = GemmRate<double>(1024, 1024, 2048, threads);
  r.memcpy_gbs = MemcpyRate();
  Say("sgemm %.1f GFLOP/s (1 thread %.1f), dgemm %.1f (1 thread %.1f), memcpy %.1f GB/s", r.sgemm, r.sgemm1, r.dgemm,
      r.dgemm1, r.memcpy_gbs);
  return r;
}

// One-thread GEMM rate measured right before a stage (the machine is shared: rates drift during a run).
double Rate1(bool f64) { return f64 ? GemmRate<double>(256, 1024, 2048, 1) : GemmRate<float>(256, 1024, 2048, 1); }

struct Row {
  std::string stage, unit;
  double measured = 0, bound = 0;  // in `unit`
  std::string bound_of;
};
std::vector<Row> g_rows;

void AddRow(std::string stage, double measured, double bound, std::string unit, std::string bound_of) {
  g_rows.push_back({std::move(stage), std::move(unit), measured, bound, std::move(bound_of)});
  const Row& r = g_rows.back();
  Say("%s: %.3g %s (bound %.3g, %s; ratio %.2f)", r.stage.c_str(), r.measured, r.unit.c_str(), r.bound,
      r.bound_of.c_str(), r.bound > 0 ? r.measured / r.bound : 0.0);
}

// A random whitened PCA of the right shape (timing does not depend on the values).
vpr::PcaModel RandomPca(int64_t dim, int64_t k) {
  vpr::PcaModel p;
  p.n_components = k;
  p.dim = dim;
  p.mean.assign(dim, 0.001f);
  p.components.resize(size_t(k) * dim);
  vpr::GaussianStream g(7);
  for (auto& c : p.components) c = static_cast<float>(g.Next() / std::sqrt(double(dim)));
  p.explained_variance.assign(k, 1.0f);
  p.solver = "random";
  return p;
}

}  // namespace

namespace {

struct World {
  vpr::synth::SynthOptions so;
  vpr::synth::SynthSummary sum;
  std::vector<vpr::ImageMasks> masks;
  std::vector<vpr::FeatureGrid> feats;
  double bytes_per_image = 0;  // masks + features as stored
};

World MakeWorld(int images, const vpr::fs::path& dir) {
  World w;
  w.so = vpr::synth::SynthOptions::Preset("pitts30k");
  w.so.db = images;
  w.so.queries = 1;
  w.so.dim = kDim;
  w.so.label_margin = 0;  // no redraws needed for timing
  Say("synthesising %d pitts30k images (640x480, D = %d) under %s", images, kDim, dir.c_str());
  w.sum = vpr::synth::WriteSynthDataset(w.so, dir);
  Say("synthesised: %.1f masks per image, grid %dx%d, SAM %dx%d", w.sum.mean_masks, w.so.GridH(), w.so.GridW(),
      w.so.SamHeight(), w.so.SamWidth());
  return w;
}

// Reads every image (masks + features, the pipeline's readers); returns seconds per image. The timed pass reads
// into buffers the allocator recycles, as in the pipeline (which keeps no image), through freshly opened files
// (libhdf5's metadata cache starts cold, as for every image of a run). A first pass keeps the images for the
// later stages; it reads into fresh memory and so pays the first touch of every page (15.5 MB per image; page
// faults are slow on this virtual machine): printed for comparison with older runs, which timed that pass.
double ReadAll(World& w) {
  const std::vector<std::string> names = vpr::MaskCache(w.sum.paths.db_masks).ImageNames();
  w.masks.clear();
  w.feats.clear();
  {
    const vpr::MaskCache mc(w.sum.paths.db_masks);
    const vpr::FeatureCache fc(w.sum.paths.db_features);
    const auto t = Clock::now();
    for (const auto& n : names) {
      w.masks.push_back(mc.Read(n, false, w.so.SamHeight(), w.so.SamWidth()));
      w.feats.push_back(fc.Read(n, w.so.GridH(), w.so.GridW(), kDim));
    }
    Say("read into fresh memory kept for the later stages (first touch of every page): %.1f ms/image",
        1e3 * Since(t) / names.size());
  }
  {
    // One image read before, so that the allocator holds the buffers a long run recycles (memory first touched
    // once per run, not per image).
    const vpr::ImageMasks m =
        vpr::MaskCache(w.sum.paths.db_masks).Read(names[0], false, w.so.SamHeight(), w.so.SamWidth());
    const vpr::FeatureGrid f =
        vpr::FeatureCache(w.sum.paths.db_features).Read(names[0], w.so.GridH(), w.so.GridW(), kDim);
  }
  const vpr::MaskCache mc(w.sum.paths.db_masks);
  const vpr::FeatureCache fc(w.sum.paths.db_features);
  double mask_s = 0, feature_s = 0;
  const double cpu0 = ThreadCpuSeconds();
  for (const auto& n : names) {
    auto t = Clock::now();
    const vpr::ImageMasks m = mc.Read(n, false, w.so.SamHeight(), w.so.SamWidth());
    mask_s += Since(t);
    t = Clock::now();
    const vpr::FeatureGrid f = fc.Read(n, w.so.GridH(), w.so.GridW(), kDim);
    feature_s += Since(t);
  }
  // CPU time of this thread beside the wall time: on the shared machine the reader gets a fraction of a core.
  Say("read: masks %.2f ms/image, features %.2f ms/image; CPU time %.2f ms/image", 1e3 * mask_s / names.size(),
      1e3 * feature_s / names.size(), 1e3 * (ThreadCpuSeconds() - cpu0) / names.size());
  double bytes = 0;
  for (size_t i = 0; i < names.size(); ++i) bytes += w.masks[i].bits.size() + 4.0 * w.feats[i].data.size();
  w.bytes_per_image = bytes / names.size();
  return (mask_s + feature_s) / names.size();
}

struct Prepared {
  std::vector<vpr::RegionSet> regions;
  std::vector<vpr::AssignedFeatures> assigned;
  double segments = 0, patches = 0, atoms = 0;  // per image
};

struct Shape {
  double segments = 0, patches = 0, atoms = 0;  // per image
};

constexpr size_t kGroup = 4;  // as experiment/pipeline.cc

// Single-thread stage times (BLAS on one thread), each against its bound at the one-thread rates.
// Returns the mean SuperSegments and patches per image.
Shape MeasureStages(const World& w, const Rates& r, const vpr::ImageDescriber& d,
                                        const vpr::Vocabulary& vocab, const vpr::PcaModel& pca) {
  const vpr::ScopedBlasThreads one(1);
  const size_t n = w.masks.size();
  Prepared p;
  // The first pass over the masks, read before the vocabulary, the PCA model and the describers were built, ran
  // 1.3-4x slower than the next passes here (their pages come back cold); the pipeline describes masks it has
  // just read into recycled buffers, so the row times a second pass and the first is printed.
  auto t = Clock::now();
  for (size_t i = 0; i < n; ++i) p.regions.push_back(d.Regions(vpr::MasksInput(w.masks[i])));
  Say("regions, first pass over the masks read before the describers were built: %.2f ms/image", 1e3 * Since(t) / n);
  t = Clock::now();
  for (size_t i = 0; i < n; ++i) p.regions[i] = d.Regions(vpr::MasksInput(w.masks[i]));
  const double regions_s = Since(t) / n;
  double mask_bytes = 0;
  for (const auto& m : w.masks) mask_bytes += m.bits.size();
  AddRow("regions (order 3)", 1e3 * regions_s, 1e3 * mask_bytes / n / (r.memcpy_gbs * 1e9), "ms/image",
         "one pass over the masks at memcpy rate");
  const double s1 = Rate1(false);
  // Timed into memory that is recycled image after image, as the pipeline's buffers are; keeping every
  // image's result would time first touches of fresh pages instead (slow page faults on this VM).
  t = Clock::now();
  for (size_t i = 0; i < n; ++i) vpr::AssignFeatures(w.feats[i], vocab);
  const double assign_s = Since(t) / n;
  for (size_t i = 0; i < n; ++i) p.assigned.push_back(vpr::AssignFeatures(w.feats[i], vocab));
  for (size_t i = 0; i < n; ++i) {
    p.segments += p.regions[i].rows();
    p.patches += p.assigned[i].num_patches;
    p.atoms += double(vpr::FactorisedVladProjector::CountAtoms(p.assigned[i], p.regions[i]));
  }
  p.segments /= n;
  p.patches /= n;
  p.atoms /= n;
  Say("%.0f patches, %.1f SuperSegments, %.1f atoms (patches in the same SuperSegments and cluster) per image",
      p.patches, p.segments, p.atoms);
  AddRow("assignment", 1e3 * assign_s, 1e3 * 2 * p.patches * kDim * kClusters / (s1 * 1e9), "ms/image",
         "N x D x C sgemm, 1 thread");
  std::vector<std::vector<double>> vlad(n);
  const double d1 = Rate1(true);
  t = Clock::now();
  for (size_t i = 0; i < n; ++i) vpr::HardVlad(p.assigned[i], p.regions[i]);  // recycled memory, as above
  const double vlad_s = Since(t) / n;
  for (size_t i = 0; i < n; ++i) vlad[i] = vpr::HardVlad(p.assigned[i], p.regions[i]);
  AddRow("aggregation (hard VLAD, f64)", 1e3 * vlad_s, 1e3 * 2 * p.segments * p.patches * kDim / (d1 * 1e9),
         "ms/image", "S x N x D dgemm, 1 thread");
  const double v = double(kClusters) * kDim;
  for (vpr::PcaPrecision prec : {vpr::PcaPrecision::kFloat64, vpr::PcaPrecision::kFloat32}) {
    const bool f64 = prec == vpr::PcaPrecision::kFloat64;
    const vpr::PcaProjector proj(pca, prec, 1);
    const double rate = Rate1(f64);
    t = Clock::now();
    for (size_t g = 0; g < n; g += kGroup) {
      std::vector<double> x;
      for (size_t i = g; i < std::min(n, g + kGroup); ++i) x.insert(x.end(), vlad[i].begin(), vlad[i].end());
      std::vector<float> y(x.size() / size_t(v) * kComponents);
      proj.Apply(x.data(), int64_t(x.size() / size_t(v)), y.data(), true);
    }
    const double s = Since(t) / n;
    AddRow(std::string("PCA projection, direct ") + (f64 ? "f64" : "f32"), 1e3 * s,
           1e3 * 2 * p.segments * v * kComponents / (rate * 1e9), "ms/image",
           std::string("S x C*D x d ") + (f64 ? "dgemm" : "sgemm") + ", 1 thread");
  }
  vlad.clear();
  for (vpr::PcaPrecision prec : {vpr::PcaPrecision::kFloat64, vpr::PcaPrecision::kFloat32}) {
    const bool f64 = prec == vpr::PcaPrecision::kFloat64;
    const vpr::FactorisedVladProjector fp(pca, kClusters, kDim, prec);
    const double rate = Rate1(f64);
    t = Clock::now();
    for (size_t g = 0; g < n; g += kGroup) {
      std::vector<vpr::FactorisedVladInput> in;
      std::vector<std::vector<float>> y;
      std::vector<float*> out;
      for (size_t i = g; i < std::min(n, g + kGroup); ++i) {
        in.push_back({&p.assigned[i], &p.regions[i]});
        y.emplace_back(size_t(p.regions[i].rows()) * kComponents);
      }
      for (auto& yi : y) out.push_back(yi.data());
      fp.Apply(in, out);
    }
    const double s = Since(t) / n;
    const double flops = vpr::FactorisedVladProjector::Flops(int64_t(p.atoms), int64_t(p.segments), kDim,
                                                             kClusters, kComponents);
    AddRow(std::string("aggregation + projection, factorised ") + (f64 ? "f64" : "f32"), 1e3 * s,
           1e3 * flops / (rate * 1e9), "ms/image",
           std::string("A x D x d + S x A x d ") + (f64 ? "dgemm" : "sgemm") + ", 1 thread");
  }
  return {p.segments, p.patches, p.atoms};
}

// Masks and features of every image read ahead on one thread, at most 4 images or 256 MiB ahead (as the
// pipeline's ImagePrefetch).
using Input = std::pair<vpr::ImageMasks, vpr::FeatureGrid>;
vpr::Prefetcher<Input> ReadAhead(const World& w, const vpr::MaskCache& mc, const vpr::FeatureCache& fc,
                                 const std::vector<std::string>& names) {
  return vpr::Prefetcher<Input>(
      names.size(), 4, size_t{256} << 20,
      [&w, &mc, &fc, &names](size_t i) {
        return Input(mc.Read(names[i], false, w.so.SamHeight(), w.so.SamWidth()),
                     fc.Read(names[i], w.so.GridH(), w.so.GridW(), kDim));
      },
      [](const Input& x) { return x.first.bits.size() + 4 * x.second.data.size(); });
}

// The pipeline's own path (read ahead as in experiment/pipeline.cc, DescribeRaw, Project in groups of 4) on
// all threads: seconds per image.
double PipelineThroughput(const World& w, const vpr::ImageDescriber& d, int threads) {
  const vpr::MaskCache mc(w.sum.paths.db_masks);
  const vpr::FeatureCache fc(w.sum.paths.db_features);
  const std::vector<std::string> names = mc.ImageNames();
  const vpr::ScopedBlasThreads one(1);
  const auto t = Clock::now();
  vpr::Prefetcher<Input> read = ReadAhead(w, mc, fc, names);
  vpr::ParallelFor((names.size() + kGroup - 1) / kGroup, threads, [&](size_t g, int) {
    std::vector<vpr::ImageDescription> group;
    for (size_t i = g * kGroup; i < std::min(names.size(), (g + 1) * kGroup); ++i) {
      const Input x = read.Take(i);
      group.push_back(d.DescribeRaw(vpr::MasksInput(x.first), x.second, false));
    }
    std::vector<vpr::ImageDescription*> ptrs;
    for (auto& x : group) ptrs.push_back(&x);
    d.Project(ptrs);
  });
  return Since(t) / names.size();
}

// The PCA training sample's path (SamplePcaTraining in experiment/pipeline.cc) at Pitts30K's ratio: read ahead
// as above, DescribeRawRows of the rows PcaSampleRows picks, on all threads: seconds per image; `rows` and
// `images_with_rows` receive the mean rows picked per image and the fraction of images with any.
double PcaSamplingThroughput(const World& w, const vpr::ImageDescriber& d, int threads, double* rows,
                             double* images_with_rows) {
  const vpr::MaskCache mc(w.sum.paths.db_masks);
  const vpr::FeatureCache fc(w.sum.paths.db_features);
  const std::vector<std::string> names = mc.ImageNames();
  const vpr::ScopedBlasThreads one(1);
  const double ratio = kFitSamples / kDbSegments;
  std::atomic<int64_t> picked{0}, with_rows{0};
  const auto t = Clock::now();
  vpr::Prefetcher<Input> read = ReadAhead(w, mc, fc, names);
  vpr::ParallelFor(names.size(), threads, [&](size_t i, int) {
    const Input x = read.Take(i);
    const vpr::RowChooser sample = [&](int S) { return vpr::PcaSampleRows(S, ratio, 42, i); };
    const int n = d.DescribeRawRows(vpr::MasksInput(x.first), x.second, sample).num_segments;
    picked += n;
    with_rows += n > 0;
  });
  const double s = Since(t) / names.size();
  *rows = double(picked) / names.size();
  *images_with_rows = double(with_rows) / names.size();
  return s;
}

}  // namespace

namespace {

// The PCA fit at scale: block Krylov, what the pipeline's `auto` picks above exact_max_dim (pca.h). Flops of
// its products at n x d -> k with blocks of b columns, s start iterations and depth q: X W, 2 per start
// iteration and per Krylov block, B = Q^T X (sgemm); projecting each new block out of the basis twice (sgemm);
// the SVQB Grams, the Rayleigh-Ritz Gram and the components (float64).
struct FitCost {
  double gemm = 0, f64 = 0, passes = 0;  // sgemm flops, float64 flops, bytes of memory passes
};
FitCost BlockKrylovFitCost(double n, double d, double k, double b, int s, int q) {
  const double m = b * (q + 1);
  FitCost c;
  c.gemm = 2 * n * d * b * (2 + 2.0 * s + 2.0 * q) + 4 * n * b * b * q * (q + 1);
  c.f64 = 2 * (1.0 + s + 2.0 * q) * n * b * b + d * m * m + 2 * d * m * k + 2 * n * m * k;
  c.passes = 3 * n * d * 4;  // mean, centring (read + write)
  return c;
}
double FitBound(const FitCost& c, const Rates& r) {
  return c.gemm / (r.sgemm * 1e9) + c.f64 / (r.dgemm * 1e9) + c.passes / (r.memcpy_gbs * 1e9);
}

// PCA training rows: Gaussian with a decaying spectrum, n x d.
std::vector<float> FitData(int64_t n, int64_t d, int threads) {
  std::vector<float> x(size_t(n) * size_t(d));
  vpr::ParallelFor(size_t(n), threads, [&](size_t i, int) {
    vpr::GaussianStream g(vpr::DeriveSeed(11, i));
    for (int64_t j = 0; j < d; ++j) x[i * d + j] = float(g.Next() / (1.0 + 0.01 * double(j)));
  });
  return x;
}

// A reduced fit measured, the full one (50,000 x 49,152 -> 1,024) projected at the same ratio to its bound.
// The reduced shape keeps (q + 1) b well below min(n, d), as at full size, so no block is deflated away.
double MeasureFit(int64_t n, int64_t d, int64_t k, const Rates& r) {
  vpr::PcaFitOptions o;
  o.n_components = k;
  o.solver = vpr::PcaSolver::kBlockKrylov;
  o.threads = r.threads;
  const int64_t p = vpr::RequestedOversamples(o, vpr::PcaSolver::kBlockKrylov), b = k + p;
  Say("PCA fit %lld x %lld -> %lld (block-krylov, b = %lld, s = %d, q = %d)", (long long)n, (long long)d,
      (long long)k, (long long)b, o.krylov_start_iterations, o.krylov_depth);
  std::vector<float> x = FitData(n, d, r.threads);
  vpr::PcaFitReport rep;
  const auto t = Clock::now();
  vpr::FitPca(x.data(), n, d, o, &rep);
  const double sec = Since(t);
  const auto cost = [&](double nn, double dd, double kk) {
    return BlockKrylovFitCost(nn, dd, kk, kk + double(p), o.krylov_start_iterations, o.krylov_depth);
  };
  const double bound = FitBound(cost(double(n), double(d), double(k)), r);
  AddRow("PCA fit " + std::to_string(n) + " x " + std::to_string(d) + " -> " + std::to_string(k), sec, bound, "s",
         rep.solver + ": sgemm products + dgemm Grams + memory passes");
  const double full_bound = FitBound(cost(kFitSamples, kFitDim, kComponents), r);
  AddRow("PCA fit 50,000 x 49,152 -> 1,024 (projected)", sec / bound * full_bound, full_bound, "s",
         "same model at full size, same ratio");
  return sec / bound * full_bound;
}

// Descriptors like whitened, L2-normalised SegVLAD ones: places of 400 consecutive segments (a Pitts30K
// place is seen by ~24 database images of ~87 SuperSegments), each made of objects of 20 segments (the
// overlapping SuperSegments of one structure), x = normalise(c_place + 0.7 c_object + 0.5 noise), all
// N(0, I); queries drawn the same way around random objects of random places.
std::vector<float> Descriptors(int64_t n, int d, int64_t db_n, uint64_t seed, bool query, int threads) {
  std::vector<float> x(size_t(n) * d);
  const int64_t chunk = 4096, objects = std::max<int64_t>(1, db_n / 20);
  vpr::ParallelFor(size_t((n + chunk - 1) / chunk), threads, [&](size_t c, int) {
    vpr::GaussianStream g(vpr::DeriveSeed(seed, c));
    for (int64_t i = int64_t(c) * chunk; i < std::min(n, int64_t(c + 1) * chunk); ++i) {
      const uint64_t object = query ? vpr::DeriveSeed(seed + 1, uint64_t(i)) % uint64_t(objects) : uint64_t(i / 20);
      vpr::GaussianStream gp(vpr::DeriveSeed(99, object / 20)), go(vpr::DeriveSeed(98, object));
      double ss = 0;
      float* row = x.data() + i * d;
      for (int j = 0; j < d; ++j) {
        const double v = gp.Next() + 0.7 * go.Next() + 0.5 * g.Next();
        row[j] = float(v);
        ss += v * v;
      }
      const float inv = float(1.0 / std::sqrt(ss));
      for (int j = 0; j < d; ++j) row[j] *= inv;
    }
  });
  return x;
}

// Mean fraction of each row's first k exact labels found among its first k approximate ones; rows of
// `approx_stride` and `exact_stride` labels.
double TopKRecall(const std::vector<int64_t>& approx, int approx_stride, const std::vector<int64_t>& exact,
                  int exact_stride, int64_t rows, int k) {
  double hit = 0;
  std::vector<int64_t> e(static_cast<size_t>(k));
  for (int64_t q = 0; q < rows; ++q) {
    std::copy_n(exact.begin() + q * exact_stride, k, e.begin());
    std::sort(e.begin(), e.end());
    for (int j = 0; j < k; ++j) hit += std::binary_search(e.begin(), e.end(), approx[size_t(q * approx_stride + j)]);
  }
  return rows > 0 ? hit / double(rows * k) : 0.0;
}

// Recall@k of the exact top-k (both searched with the same k).
double Recall(const vpr::SearchResult& approx, const vpr::SearchResult& exact) {
  return TopKRecall(approx.labels, approx.k, exact.labels, exact.k, exact.nq, exact.k);
}

}  // namespace

namespace {

// Work of an index kind at a size, in the units its time scales with (distance computations of d floats,
// list entries, graph hops): build and search scale differently, so each is projected by its own ratio.
struct Work {
  double build = 0, search = 0;
};

Work IndexWork(const std::string& spec, double n, double nq, double d) {
  std::vector<double> p;
  const std::string kind = spec.substr(0, spec.find(':'));
  for (size_t at = spec.find(':'); at != std::string::npos; at = spec.find(':', at + 1))
    p.push_back(std::atof(spec.c_str() + at + 1));
  const double log_n = std::log2(std::max(n, 2.0));
  if (kind == "ivf-flat" || kind == "ivf-pq" || kind == "ivf-gemm") {
    const double nlist = p[0], nprobe = kind == "ivf-pq" ? p[3] : p[1];
    const double train = 10 * std::min(n, 64 * nlist) * nlist * d;  // seeded k-means on a sample
    const double list = n / nlist;
    if (kind != "ivf-pq") return {train + n * nlist * d, nq * (nlist * d + nprobe * list * d)};
    const double m = p[1], ksub = std::pow(2.0, p[2]), rerank = p[4];
    return {train + n * nlist * d + 10 * std::min(n, 256 * ksub) * ksub * d + n * ksub * d,
            nq * (nlist * d + nprobe * ksub * m + nprobe * list * m + rerank * d)};
  }
  if (kind == "hnsw") {
    const double m = p[0], efc = p[1], efs = p[2];
    return {n * efc * 2 * m * d * log_n, nq * efs * 2 * m * d * log_n};
  }
  if (kind == "flann-kdtree") return {n * log_n * p[0] * d, nq * p[1] * d * log_n};
  if (kind == "flann-kmeans") return {n * d * p[0] * p[1] * log_n, nq * (p[2] + p[0] * log_n) * d};
  return {n * d, nq * n * d};  // flat
}

// Storage of a spec at 871K x 1024: codes + ids + centroids + codebooks for the IVF indexes (their fixed
// parts do not scale with n); `scaled` (the sample's bytes scaled by n) for the others.
double FullStorage(const std::string& spec, double scaled) {
  std::vector<double> p;
  for (size_t at = spec.find(':'); at != std::string::npos; at = spec.find(':', at + 1))
    p.push_back(std::atof(spec.c_str() + at + 1));
  const double n = kDbSegments, d = kComponents;
  if (spec.rfind("ivf-flat", 0) == 0) return n * (4 * d + 8) + p[0] * d * 4;
  if (spec.rfind("ivf-gemm", 0) == 0) return n * (4 * d + 12) + p[0] * (d + 1) * 4;  // + norms
  if (spec.rfind("ivf-pq", 0) == 0) return n * (p[1] * p[2] / 8 + 8) + p[0] * d * 4 + std::pow(2.0, p[2]) * d * 4;
  return scaled;
}

struct IndexRow {
  std::string spec, full_spec;
  double build_s = 0, search_s = 0, recall = 0, storage = 0;        // measured at the sample size
  double full_build_s = 0, full_search_s = 0, full_storage = 0;     // projected to Pitts30K
};

// An ivf-gemm index built for the spec before (same lists, other NPROBE) is searched again with SetNprobe
// instead of being rebuilt; its build time is the first one's.
bool SameIvfLists(const std::string& a, const std::string& b) {
  if (a.rfind("ivf-gemm:", 0) != 0 || b.rfind("ivf-gemm:", 0) != 0) return false;
  if (a.find("recall=") != std::string::npos || b.find("recall=") != std::string::npos) return false;
  const auto strip = [](std::string s) {  // "ivf-gemm:NLIST:NPROBE[:seed=N]" without NPROBE
    const size_t p1 = s.find(':', 9), p2 = s.find(':', p1 + 1);
    return s.substr(0, p1) + (p2 == std::string::npos ? "" : s.substr(p2));
  };
  return strip(a) == strip(b);
}

// Work units per second of an ivf-gemm build (its k-means and list assignment, IndexWork's units) measured
// once per run on 32,768 descriptors into 512 lists: products of 32,768 x 512 x 1,024 run near the sgemm
// rate, as the full-size build's (262,144 x 4,096 x 1,024) do; the quick sample's (2,944 x 46) do not.
double IvfBuildRate(const Rates& r) {
  static const double rate = [&] {
    const int d = kComponents;
    const int64_t n = 32768;
    const std::string spec = "ivf-gemm:512:1";
    const std::vector<float> x = Descriptors(n, d, n, 7, false, r.threads);
    Say("ivf-gemm build calibration: %s on %lld descriptors", spec.c_str(), (long long)n);
    const auto t = Clock::now();
    auto index = vpr::MakeIndex(spec, d, r.threads);
    index->Add(x.data(), n);
    const double sec = Since(t), work = IndexWork(spec, double(n), 0, d).build;
    Say("ivf-gemm build calibration: %.2f s, %.1f GFLOP/s of products", sec, 2 * work / sec / 1e9);
    return work / sec;
  }();
  return rate;
}

// `target` ("ivf-gemm:NLIST:recall=R", the index's own spec or the full-size one it stands for) with the NPROBE
// the index's tuning chose; other specs unchanged. A sample keeps the full-size list length (DefaultSpecs), so
// a neighbourhood spans as many lists in both and the full-size index is counted with the same NPROBE
// (measured: 1 of 94 lists on the quick sample, 1 of 2,048 at full size, recall@50 0.99 in both).
std::string ResolvedSpec(const vpr::IvfGemmIndex& ivf, const std::string& target) {
  if (target.find("recall=") == std::string::npos) return target;
  const int full_nlist = std::stoi(target.substr(9, target.find(':', 9) - 9));
  return "ivf-gemm:" + std::to_string(full_nlist) + ":" + std::to_string(std::min(full_nlist, ivf.ProbeFor(kSearchK).nprobe));
}

// An approximate index built on db (or reused, see SameIvfLists) and timed on all nq queries.
IndexRow MeasureIndex(const std::string& spec, const std::string& full_spec, const std::vector<float>& db,
                      const std::vector<float>& q, int64_t nq, const vpr::SearchResult& exact, const Rates& r,
                      std::unique_ptr<vpr::Index>& last, std::string& last_spec, double& last_build_s) {
  const int d = kComponents;
  const int64_t n = int64_t(db.size()) / d;
  IndexRow row{spec, full_spec};
  if (last && SameIvfLists(last_spec, spec)) {
    auto& ivf = dynamic_cast<vpr::IvfGemmIndex&>(*last);
    ivf.SetNprobe(std::stoi(spec.substr(spec.find(':', 9) + 1)));  // the NPROBE field
    row.build_s = last_build_s;
    Say("index %s: the lists of %s, searching", spec.c_str(), last_spec.c_str());
  } else {
    last.reset();  // one copy of the database at a time
    Say("index %s: building", spec.c_str());
    const auto t = Clock::now();
    last = vpr::MakeIndex(spec, d, r.threads);
    {
      vpr::Progress build("index build " + spec, 1);  // a line every 30 s in logs
      last->Add(db.data(), n);
    }
    row.build_s = last_build_s = Since(t);
    Say("index %s: built in %.1f s, searching", spec.c_str(), row.build_s);
  }
  last_spec = spec;
  const auto* ivf = dynamic_cast<const vpr::IvfGemmIndex*>(last.get());
  double tune_s = 0;  // recall=R: choosing NPROBE (a search of its sample, once per index), timed apart
  if (ivf && ivf->options().recall > 0) {
    const auto t = Clock::now();
    const vpr::IvfGemmIndex::Probe p = ivf->ProbeFor(kSearchK);
    tune_s = Since(t);
    Say("index %s: NPROBE %d of %d lists chosen in %.1f s (recall@%d %.4f on %lld database vectors)", spec.c_str(),
        p.nprobe, ivf->options().nlist, tune_s, kSearchK, p.sample_recall, (long long)p.sample_rows);
  }
  const int64_t scanned0 = ivf ? ivf->scanned_entries() : 0;
  // The machine is shared: the bound of its products uses the sgemm rate measured right before the search.
  const double sgemm_now = ivf ? GemmRate<float>(1024, 1024, 2048, r.threads) : r.sgemm;
  const auto t = Clock::now();
  const vpr::SearchResult res = vpr::SearchWithProgress(*last, q.data(), nq, kSearchK, 65536);
  row.search_s = Since(t);
  row.recall = Recall(res, exact);
  row.storage = double(last->StorageBytes());
  if (ivf) {  // its products: queries x centroids, then every probed list entry against its query
    const double flops = 2.0 * d * (double(nq) * ivf->options().nlist + double(ivf->scanned_entries() - scanned0));
    Say("index %s: %.1f GFLOP/s of products (%.3g GFLOP), %.2f of the sgemm rate %.1f GFLOP/s measured before it",
        spec.c_str(), flops / row.search_s / 1e9, flops / 1e9, flops / row.search_s / 1e9 / sgemm_now, sgemm_now);
    AddRow("search " + spec + " " + std::to_string(n) + " x " + std::to_string(nq), row.search_s,
           flops / (sgemm_now * 1e9), "s", "its products at the sgemm rate measured before it");
  }
  // Under recall=R the work is that of the NPROBE the tuning chose (ResolvedSpec).
  const std::string work_spec = ivf ? ResolvedSpec(*ivf, spec) : spec;
  const std::string full_work_spec = ivf ? ResolvedSpec(*ivf, full_spec) : full_spec;
  if (work_spec != spec) Say("index %s: counted as %s, projected as %s", spec.c_str(), work_spec.c_str(), full_work_spec.c_str());
  const Work w = IndexWork(work_spec, double(n), double(nq), d),
             wf = IndexWork(full_work_spec, kDbSegments, kQuerySegments, d);
  // ivf-gemm's build is sgemm k-means: at the sample's few lists its products are too small to run at the
  // full-size rate, so the rate comes from a calibration build at shapes where they do.
  // The tuning's exact search of its sample grows with the database.
  row.full_build_s = ivf ? wf.build / IvfBuildRate(r) + tune_s * kDbSegments / double(n) : row.build_s * wf.build / w.build;
  row.build_s += tune_s;
  row.full_search_s = row.search_s * wf.search / w.search;
  row.full_storage = FullStorage(full_spec, row.storage * kDbSegments / double(n));
  Say("index %s: search %.2f s, recall@%d %.4f (%lld queries), storage %.1f MB; projected as %s: build %.0f s, "
      "search %.0f s", spec.c_str(), row.search_s, kSearchK, row.recall, (long long)exact.nq, row.storage / 1e6,
      full_spec.c_str(), row.full_build_s, row.full_search_s);
  return row;
}

// Exact search (flat) of the first nr queries and each approximate index on n x d descriptors with nq
// queries (recall on the first nr), then projected.
std::vector<IndexRow> MeasureSearch(int64_t n, int64_t nq, int64_t nr,
                                    const std::vector<std::pair<std::string, std::string>>& specs, const Rates& r,
                                    double* exact_full_s, double* rank_s) {
  const int d = kComponents;
  Say("search: %lld database x %lld query descriptors, d = %d, k = %d", (long long)n, (long long)nq, d, kSearchK);
  const std::vector<float> db = Descriptors(n, d, n, 5, false, r.threads);
  const std::vector<float> q = Descriptors(nq, d, n, 6, true, r.threads);
  Say("descriptors drawn (%.2f GB)", 4.0 * double(n + nq) * d / 1e9);
  auto t = Clock::now();
  auto flat = vpr::MakeIndex("flat", d, r.threads);
  flat->Add(db.data(), n);
  const double flat_build = Since(t);
  t = Clock::now();
  const vpr::SearchResult exact = vpr::SearchWithProgress(*flat, q.data(), nr, kSearchK);
  const double flat_search = Since(t);
  flat.reset();
  const double bound = 2.0 * double(n) * double(nr) * d / (r.sgemm * 1e9);
  AddRow("exact search " + std::to_string(n) + " x " + std::to_string(nr), flat_search, bound, "s", "sgemm");
  const double scale = kDbSegments / double(n) * kQuerySegments / double(nr);
  *exact_full_s = flat_search * scale + flat_build * kDbSegments / double(n);
  AddRow("exact search 871K x 592K (projected)", flat_search * scale, bound * scale, "s", "sgemm, 1.06e15 flop");
  // Ranking: query images of 87 segments, database images of 87.
  vpr::SegmentMatches m;
  m.rows = nr;
  m.k = kSearchK;
  m.labels = exact.labels;
  m.distances = exact.distances;
  std::vector<int64_t> offsets, image_of(static_cast<size_t>(n));
  for (int64_t i = 0; i <= nr; i += 87) offsets.push_back(i);
  if (offsets.back() != nr) offsets.push_back(nr);
  for (int64_t i = 0; i < n; ++i) image_of[i] = i / 87;
  t = Clock::now();
  vpr::RankImages(m, offsets, image_of, vpr::RankingOptions{});
  *rank_s = Since(t) / double(offsets.size() - 1);
  AddRow("ranking (simw, K' = 50)", 1e3 * *rank_s, 1e3 * 87.0 * kSearchK * 16 / (r.memcpy_gbs * 1e9), "ms/query",
         "one pass over its matches");
  std::vector<IndexRow> rows;
  std::unique_ptr<vpr::Index> last;
  std::string last_spec;
  double last_build_s = 0;
  for (const auto& [spec, full_spec] : specs)
    rows.push_back(MeasureIndex(spec, full_spec, db, q, nq, exact, r, last, last_spec, last_build_s));
  return rows;
}

void PrintTables(const Rates& r, const std::vector<IndexRow>& idx) {
  std::printf("\nsgemm %.1f GFLOP/s (1 thread %.1f), dgemm %.1f GFLOP/s (1 thread %.1f), memcpy %.1f GB/s, %d threads\n\n",
              r.sgemm, r.sgemm1, r.dgemm, r.dgemm1, r.memcpy_gbs, r.threads);
  std::printf("| stage | measured | bound | ratio | bound of |\n|---|---:|---:|---:|---|\n");
  for (const Row& x : g_rows)
    std::printf("| %s | %.3g %s | %.3g %s | %.2f | %s |\n", x.stage.c_str(), x.measured, x.unit.c_str(), x.bound,
                x.unit.c_str(), x.bound > 0 ? x.measured / x.bound : 0.0, x.bound_of.c_str());
  if (idx.empty()) return;
  std::printf("\n| index (sample) | build s | search s | recall@%d vs exact | storage MB | projected as | build s | "
              "search s | storage GB |\n|---|---:|---:|---:|---:|---|---:|---:|---:|\n", kSearchK);
  for (const IndexRow& x : idx)
    std::printf("| %s | %.2f | %.2f | %.4f | %.1f | %s | %.0f | %.0f | %.3f |\n", x.spec.c_str(), x.build_s, x.search_s,
                x.recall, x.storage / 1e6, x.full_spec.c_str(), x.full_build_s, x.full_search_s, x.full_storage / 1e9);
}

}  // namespace

struct ImageStages {
  double pipe_fact = 0, pipe_raw = 0, fit_s = 0;  // s/image (factorised describe, PCA sampling), s
};

// Every stage before the search: read, regions, assignment, aggregation, projection, describe, PCA fit.
ImageStages MeasureImageStages(int images, const std::string& data, const Rates& rates, bool quick, bool read_only) {
  const int threads = rates.threads;
  World w = MakeWorld(images, data);
  const double read_s = ReadAll(w);
  AddRow("read (masks + features)", 1e3 * read_s, 1e3 * w.bytes_per_image / (rates.memcpy_gbs * 1e9), "ms/image",
         "its bytes at memcpy rate");
  if (read_only) {
    vpr::fs::remove_all(data);
    return {};
  }
  const vpr::Vocabulary vocab = vpr::Vocabulary::Load(w.sum.paths.vocabulary);
  const vpr::PcaModel pca = RandomPca(int64_t(kClusters) * kDim, kComponents);
  const vpr::GridMapping grid(w.so.width, w.so.height, w.so.SamWidth(), w.so.SamHeight());
  vpr::DescribeOptions direct;
  direct.regions.order = 3;
  direct.factorised = false;
  vpr::DescribeOptions fact = direct;
  fact.factorised = true;
  const vpr::ImageDescriber d_direct(direct, grid, &vocab, &pca, kDim), d_fact(fact, grid, &vocab, &pca, kDim);
  const auto [segments, patches, atoms] = MeasureStages(w, rates, d_direct, vocab, pca);
  Say("pipeline throughput on %d threads (read + describe + project, groups of 4)", threads);
  ImageStages st;
  const double pipe_direct = PipelineThroughput(w, d_direct, threads);
  st.pipe_fact = PipelineThroughput(w, d_fact, threads);
  // Bounds on all threads: the bytes read at memcpy rate over the threads, the assignment at the sgemm rate,
  // the VLAD + PCA (direct) or factorised products at the dgemm rate.
  const Rates now = MeasureRates(threads);
  const double v = double(kClusters) * kDim;
  const double io = (w.bytes_per_image / (now.memcpy_gbs * 1e9)) / threads,
               assign = 2 * patches * kDim * kClusters / (now.sgemm * 1e9);
  const double b_direct = io + assign + (2 * segments * patches * kDim + 2 * segments * v * kComponents) / (now.dgemm * 1e9);
  const double b_fact =
      io + assign +
      vpr::FactorisedVladProjector::Flops(int64_t(atoms), int64_t(segments), kDim, kClusters, kComponents) /
          (now.dgemm * 1e9);
  AddRow("describe, pipeline, direct f64 (all threads)", 1e3 * pipe_direct, 1e3 * b_direct, "ms/image",
         "read at memcpy / threads + products at the all-thread rates");
  AddRow("describe, pipeline, factorised f64 (all threads)", 1e3 * st.pipe_fact, 1e3 * b_fact, "ms/image",
         "read at memcpy / threads + products at the all-thread rates");
  // The PCA training sample reads every database image and aggregates only its sampled SuperSegments (SPEC
  // 1.4's per-image ratio); images with none picked skip the assignment too.
  const vpr::ImageDescriber d_raw(direct, grid, &vocab, nullptr, kDim);
  double kept = 0, assigned = 0;
  st.pipe_raw = PcaSamplingThroughput(w, d_raw, threads, &kept, &assigned);
  AddRow("PCA sampling (sampled rows without PCA, all threads)", 1e3 * st.pipe_raw,
         1e3 * (io + assigned * assign + 2 * kept * patches * kDim / (now.dgemm * 1e9)), "ms/image",
         "read at memcpy / threads + assignment + VLAD of the kept rows at the all-thread rates");
  w = World{};
  vpr::fs::remove_all(data);

  // Rates again right before each of the last stages (the machine is shared; they drift during a run).
  const Rates fit_rates = MeasureRates(threads);
  st.fit_s =
      quick ? MeasureFit(4096, 16384, 256, fit_rates) : MeasureFit(8192, int64_t(kFitDim), kComponents, fit_rates);
  return st;
}

// The indexes measured, each as (spec on the sample, spec it stands for at full size). On a small sample
// the faiss indexes probe the same fraction of lists as at full size; ivf-gemm keeps the list length
// (~425 entries at 2,048 lists, ~213 at 4,096, ~106 at 8,192) and NPROBE of its full-size spec, so its list products have
// about the full-size shapes (~350 queries per list on 1,000 queries, ~256 at full size in tiles of 65,536;
// blocks of at most 256), and the cost model scales mostly the coarse assignment. At full size each is
// measured as itself; a sample's recall probes a far larger fraction of the lists than its full-size spec.
std::vector<std::pair<std::string, std::string>> DefaultSpecs(int64_t db) {
  std::vector<std::pair<std::string, std::string>> specs;
  if (db < 200000)
    specs = {{"ivf-flat:128:8", "ivf-flat:1024:64"},
             {"ivf-pq:128:64:8:8:200", "ivf-pq:1024:64:8:64:200"},
             {"hnsw:16:40:64", "hnsw:16:40:64"},
             {"flann-kmeans:32:5:256", "flann-kmeans:32:5:256"},
             {"ivf-gemm:" + std::to_string(std::max<int64_t>(1, db / 425)) + ":8", "ivf-gemm:2048:8"},
             {"ivf-gemm:" + std::to_string(std::max<int64_t>(1, db / 425)) + ":16", "ivf-gemm:2048:16"},
             {"ivf-gemm:" + std::to_string(std::max<int64_t>(1, db / 213)) + ":16", "ivf-gemm:4096:16"},
             {"ivf-gemm:" + std::to_string(std::max<int64_t>(1, db / 213)) + ":32", "ivf-gemm:4096:32"},
             {"ivf-gemm:" + std::to_string(std::max<int64_t>(1, db / 106)) + ":32", "ivf-gemm:8192:32"},
             {"ivf-gemm:" + std::to_string(std::max<int64_t>(1, db / 425)) + ":recall=0.95", "ivf-gemm:2048:recall=0.95"}};
  else
    specs = {{"ivf-gemm:2048:8", "ivf-gemm:2048:8"},   {"ivf-gemm:2048:16", "ivf-gemm:2048:16"},
             {"ivf-gemm:4096:16", "ivf-gemm:4096:16"}, {"ivf-gemm:4096:32", "ivf-gemm:4096:32"},
             {"ivf-gemm:8192:32", "ivf-gemm:8192:32"}, {"ivf-pq:1024:64:8:32:100", "ivf-pq:1024:64:8:32:100"},
             {"ivf-flat:1024:64", "ivf-flat:1024:64"},   {"ivf-gemm:2048:recall=0.95", "ivf-gemm:2048:recall=0.95"}};
  if (!vpr::HaveFaiss())
    std::erase_if(specs, [](const auto& s) { return s.first.rfind("ivf-gemm", 0) != 0; });
  return specs;
}

namespace {

// ---- End to end (issue 8: "image-level R@1 within 0.5 points of exact"): the real pipeline (RunPipeline) on a
// synthesised dataset, once with exact search and once per approximate index, everything else equal. The
// runs share one work folder, so the PCA fit and the descriptors of the first (flat) run are artefacts the
// others read back (their keys exclude index.spec); only index build, search, ranking and evaluation repeat.

struct EndToEndSizes {
  int db = 0, queries = 0, components = 0;  // images, images, PCA components
  double masks_per_image = 0;
  // Each object's own offset from its prototype (synth instance_spread): 0.3 gives exact R@1 93.8 (quick) and
  // 90.0 (default), where SegVLAD's Pitts30K R@1 is 93.2 (paper Table 11); at 0 (every copy of a shared
  // object alike) exact R@1 is 23.7 / 32.4 and the ranking turns on which of many equal copies a search returns.
  double instance_spread = 0.3;
};

const std::vector<int> kEndToEndRecallAt = {1, 5, 10};

struct EndToEndRow {
  std::string spec;
  std::vector<double> recall;  // image-level, at eval.recall_at (1, 5, 10)
  double segment_recall = 0;   // of the exact top-K' per query segment (K' = ranking.segments_per_query)
  int segment_k = 0;           // K'
  double build_s = 0, search_s = 0, total_s = 0;
  int64_t db_segments = 0, q_segments = 0, evaluated = 0;  // evaluated: query images in the recall's denominator
};

// The indexes run end to end, sized to the n database SuperSegments at dimension d: IVF lists of ~64 entries
// probed at 1/16, 1/8 and 1/4 of the lists (a sample cannot have both the list length and the probed fraction
// of the full-size ivf-gemm:4096:16, 1/256), PQ of d/8 bytes re-ranking 2 x k, and the bench's HNSW and FLANN
// (HNSW searches max(EFS, k) = k = 200 candidates).
std::vector<std::string> EndToEndSpecs(int64_t n, int d, int k) {
  const int64_t nlist = std::max<int64_t>(4, n / 64), p8 = std::max<int64_t>(1, nlist / 8);
  const std::string l = std::to_string(nlist);
  std::vector<std::string> specs;
  for (int64_t div : {16, 8, 4}) specs.push_back("ivf-gemm:" + l + ":" + std::to_string(std::max<int64_t>(1, nlist / div)));
  for (const char* r : {"0.95", "0.99"}) specs.push_back("ivf-gemm:" + l + ":recall=" + r);
  if (vpr::HaveFaiss()) {
    specs.push_back("ivf-flat:" + l + ":" + std::to_string(p8));
    specs.push_back("ivf-pq:" + l + ":" + std::to_string(d / 8) + ":8:" + std::to_string(p8) + ":" + std::to_string(2 * k));
    specs.push_back("hnsw:16:40:64");
  }
  if (vpr::HaveFlann()) {
    specs.push_back("flann-kmeans:32:5:256");
    specs.push_back("flann-kmeans:32:5:1024");
  }
  return specs;
}

// Mean fraction of each query segment's exact top-k found in the approximate top-k.
double SegmentRecall(const vpr::SegmentMatches& approx, const vpr::SegmentMatches& exact, int k) {
  return TopKRecall(approx.labels, approx.k, exact.labels, exact.k, exact.rows, k);
}

EndToEndRow EndToEndRun(const vpr::Dataset& ds, vpr::PipelineConfig c, const vpr::DatasetContext& ctx,
                        const vpr::RunOptions& o, const std::string& spec, const vpr::SegmentMatches* exact,
                        vpr::SegmentMatches* matches) {
  c.index.spec = spec;
  const vpr::RunOutput out = vpr::RunPipeline(ds, c, ctx, o);
  EndToEndRow row{spec, out.recall.recall};
  const auto& t = out.result.at("time_s");
  row.build_s = t.at("index_build").get<double>();
  row.search_s = t.at("search").get<double>();
  row.total_s = t.at("total").get<double>();
  row.db_segments = out.db.segments();
  row.q_segments = out.q.segments();
  row.evaluated = out.recall.denominator;
  const int kv = std::min(c.ranking.segments_per_query, c.index.search_k);
  row.segment_k = kv;
  row.segment_recall = exact ? SegmentRecall(out.matches, *exact, kv) : 1.0;
  if (matches) *matches = out.matches;
  return row;
}

// The end-to-end row standing for a full-size spec: ivf-gemm:NLIST:recall=R by the same recall=R (the end-to-end
// lists are fewer), other kinds by the same spec; fixed-NPROBE IVF specs have none (the end-to-end run cannot
// probe their full-size fraction of the lists).
const EndToEndRow* EndToEndCounterpart(const std::string& full_spec, const std::vector<EndToEndRow>& rows) {
  const size_t r = full_spec.find(":recall=");
  for (const EndToEndRow& e : rows) {
    if (r != std::string::npos) {
      const size_t er = e.spec.find(":recall=");
      if (er != std::string::npos && e.spec.substr(0, 9) == full_spec.substr(0, 9) && e.spec.substr(er) == full_spec.substr(r))
        return &e;
    } else if (e.spec == full_spec && e.spec.rfind("ivf-", 0) != 0) {
      return &e;
    }
  }
  return nullptr;
}

void PrintEndToEnd(const std::vector<EndToEndRow>& rows) {
  if (rows.empty()) return;
  const std::vector<int> ks = kEndToEndRecallAt;
  const int kv = rows[0].segment_k;
  std::printf("\n| index (end to end) |");
  for (int k : ks) std::printf(" R@%d |", k);
  for (int k : ks) std::printf(" R@%d - exact |", k);
  std::printf(" segment recall@%d vs exact | build s | search s |\n|---|", kv);
  for (size_t i = 0; i < 2 * ks.size() + 3; ++i) std::printf("---:|");
  std::printf("\n");
  for (const EndToEndRow& r : rows) {
    std::printf("| %s |", r.spec.c_str());
    for (double x : r.recall) std::printf(" %.2f |", 100 * x);
    for (size_t i = 0; i < r.recall.size(); ++i) std::printf(" %+.2f |", 100 * (r.recall[i] - rows[0].recall[i]));
    std::printf(" %.4f | %.3f | %.3f |\n", r.segment_recall, r.build_s, r.search_s);
  }
}

// --quick: 100 + 100 images of ~40 masks (~4,000 database SuperSegments), PCA to 128; default: 500 + 300 images
// (~20,000), PCA to 256. db / queries > 0 override the image counts.
EndToEndSizes EndToEndDefaults(bool quick, int db, int queries) {
  EndToEndSizes z{quick ? 100 : 500, quick ? 100 : 300, quick ? 128 : 256, 40};
  if (db > 0) z.db = db;
  if (queries > 0) z.queries = queries;
  return z;
}

// Synthesises the dataset under dir (the `small` preset's shapes: 448x336, D = 128, C = 32), runs every spec
// end to end (a line per spec); dir is removed at the end, and its parent when that leaves it empty.
std::vector<EndToEndRow> MeasureEndToEnd(const EndToEndSizes& z, const vpr::fs::path& dir, int threads) {
  vpr::synth::SynthOptions so = vpr::synth::SynthOptions::Preset("small");
  so.db = z.db;
  so.queries = z.queries;
  so.masks_per_image = z.masks_per_image;
  so.images = false;
  so.threads = threads;
  so.instance_spread = z.instance_spread;
  Say("end to end: synthesising %d database + %d query images (small preset, %.0f masks per image, instance spread "
      "%.2f) under %s", z.db, z.queries, z.masks_per_image, z.instance_spread, dir.c_str());
  const vpr::synth::SynthSummary sum = vpr::synth::WriteSynthDataset(so, dir);
  Say("end to end: synthesised, loading the dataset");
  vpr::DatasetContext ctx;
  ctx.data_root = dir;
  const vpr::Dataset ds = vpr::LoadDatasetFile(sum.paths.dataset_yaml, ctx);
  vpr::PipelineConfig c = vpr::PipelineConfig::Defaults(vpr::RegionSourceKind::kSam);
  c.pca.fit.n_components = z.components;
  c.pca.fit.solver = vpr::PcaSolver::kBlockKrylov;  // what `auto` picks at scale; the exact solver is slower here
  c.eval.recall_at = kEndToEndRecallAt;
  vpr::RunOptions o;
  o.work_dir = dir / "work";
  o.threads = threads;
  o.keep_descriptors = false;
  Say("end to end: flat (exact search; describes both splits and fits the PCA, %d components)", z.components);
  vpr::SegmentMatches exact;
  std::vector<EndToEndRow> rows = {EndToEndRun(ds, c, ctx, o, "flat", nullptr, &exact)};
  const int64_t n = rows[0].db_segments;
  const int kv = rows[0].segment_k;
  const auto say_row = [&](const EndToEndRow& r) {
    Say("end to end %s: R@1 %.2f R@5 %.2f R@10 %.2f (R@1 %+.2f vs exact), segment recall@%d %.4f, build %.3f s, "
        "search %.3f s, run %.1f s", r.spec.c_str(), 100 * r.recall[0], 100 * r.recall[1], 100 * r.recall[2],
        100 * (r.recall[0] - rows[0].recall[0]), kv, r.segment_recall, r.build_s, r.search_s, r.total_s);
  };
  say_row(rows[0]);
  Say("end to end: %lld database / %lld query SuperSegments, %lld query images evaluated", (long long)n,
      (long long)rows[0].q_segments, (long long)rows[0].evaluated);
  for (const std::string& spec : EndToEndSpecs(n, z.components, c.index.search_k)) {
    rows.push_back(EndToEndRun(ds, c, ctx, o, spec, &exact, nullptr));
    say_row(rows.back());
  }
  vpr::fs::remove_all(dir);
  std::error_code ec;
  vpr::fs::remove(dir.parent_path(), ec);  // only when empty
  return rows;
}

// --cell-memory (issue 8, "peak RSS of a full cell under 12 GB"): the two largest phases of a full cell in one
// process, in the pipeline's order and holding what it holds: the PCA fit of 50,000 x 49,152 -> 1,024 (the
// training matrix freed after it, the model kept, as FitPcaStage does); then 871K database and 592K query
// descriptors (d = 1,024), the index built from the database, whose descriptors are then freed (SearchStage
// without keep_descriptors), and every query searched at the pipeline's search_k = 200, the matches kept.
// Describing holds less than either (the descriptors so far plus a few images' buffers).
void MeasureCellMemory(const std::string& spec, int threads) {
  const int64_t n = int64_t(kDbSegments), nq = int64_t(kQuerySegments), d = kComponents;
  const int k = 200;
  std::optional<vpr::PcaModel> model;
  double fit_peak = 0;
  {
    Say("cell memory: PCA fit %.0f x %.0f -> %d (block-krylov)", kFitSamples, kFitDim, kComponents);
    std::vector<float> x = FitData(int64_t(kFitSamples), int64_t(kFitDim), threads);
    vpr::PcaFitOptions o;
    o.n_components = kComponents;
    o.solver = vpr::PcaSolver::kBlockKrylov;
    o.threads = threads;
    const auto t = Clock::now();
    model = vpr::FitPca(x.data(), int64_t(kFitSamples), int64_t(kFitDim), o);
    fit_peak = vpr::ProcessStatusGiB("VmHWM:");
    Say("cell memory: fitted in %.0f s; peak RSS %.2f GiB", Since(t), fit_peak);
  }
  std::vector<float> db = Descriptors(n, int(d), n, 5, false, threads);
  const std::vector<float> q = Descriptors(nq, int(d), n, 6, true, threads);
  Say("cell memory: %lld database + %lld query descriptors drawn (%.2f GB); RSS %.2f GiB", (long long)n, (long long)nq,
      4.0 * double(n + nq) * double(d) / 1e9, vpr::ProcessStatusGiB("VmRSS:"));
  auto t = Clock::now();
  auto index = vpr::MakeIndex(spec, int(d), threads);
  index->Add(db.data(), n);
  std::vector<float>().swap(db);
  Say("cell memory: %s built in %.0f s; peak RSS so far %.2f GiB", spec.c_str(), Since(t), vpr::ProcessStatusGiB("VmHWM:"));
  t = Clock::now();
  const vpr::SearchResult res = vpr::SearchWithProgress(*index, q.data(), nq, k, 65536);
  Say("cell memory: %lld queries searched (k = %d) in %.0f s", (long long)res.nq, k, Since(t));
  std::printf("cell memory (%s): peak RSS %.2f GiB (PCA fit phase %.2f GiB), RSS at the end %.2f GiB, "
              "PCA model %lld x %lld kept\n", spec.c_str(), vpr::ProcessStatusGiB("VmHWM:"), fit_peak,
              vpr::ProcessStatusGiB("VmRSS:"), (long long)model->n_components, (long long)model->dim);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_scale: every stage of a Pitts30K cell vs its bound, and the projected cell time"};
  bool quick = false, search_only = false, read_only = false, end_to_end = false;
  int e2e_db = 0, e2e_queries = 0;
  double e2e_spread = -1;
  int threads = 0, images = 0;
  int64_t db = 0, queries = 0, recall_queries = 0;
  std::vector<std::string> index_specs;
  std::string data = "/tmp/vprbench-bench-scale";
  app.add_flag("--quick", quick, "Small samples (under 2 minutes)");
  app.add_flag("--search-only", search_only, "Only the search stage (exact and the indexes)");
  app.add_flag("--read-only", read_only, "Only the read stage (synthesis, then reading every image once)");
  app.add_flag("--end-to-end", end_to_end,
               "Only the end-to-end stage (the pipeline with exact search and each approximate index; also the "
               "last stage of the default and --quick runs)");
  app.add_option("--e2e-db", e2e_db, "End-to-end stage: database images (default 500, --quick 100)");
  app.add_option("--e2e-queries", e2e_queries, "End-to-end stage: query images (default 300, --quick 100)");
  app.add_option("--e2e-instance-spread", e2e_spread,
                 "End-to-end stage: each object's offset from its prototype (synth instance_spread; default 0.3)");
  std::string cell_memory;
  app.add_option("--cell-memory", cell_memory,
                 "Only the memory of a full cell with this index: the full-size PCA fit, then build and search of "
                 "871K x 592K descriptors at k = 200, in one process (peak RSS)");
  app.add_option("--threads", threads, "Threads (default: all cores)");
  app.add_option("--images", images, "Images for the per-image stages (default 200, --quick 12)");
  app.add_option("--db", db, "Database descriptors for the search stage (default 871000, --quick 40000)");
  app.add_option("--queries", queries, "Query descriptors searched (default 20000, --quick 2000)");
  app.add_option("--recall-queries", recall_queries,
                 "Queries searched exactly, for the recall and the exact projection (default: all)");
  app.add_option("--index", index_specs,
                 "Index to measure, SPEC or SPEC/FULL_SPEC (the full-size spec it stands for); repeatable "
                 "(default: a built-in list)");
  app.add_option("--data", data, "Folder for the synthetic caches (removed at exit)");
  CLI11_PARSE(app, argc, argv);
  vpr::KeepFreedMemory();
  threads = vpr::ResolveThreads(threads);
  if (images == 0) images = quick ? 8 : 200;
  // --quick: 40,000 x 2,000 is the smallest sample whose exact search runs at its full-size ratio to sgemm
  // (measured 1.18 at 10,000 x 1,000, 1.09 at 20,000 x 2,000, 1.00 at 40,000 x 2,000; 1.07 at 871K x 2,000).
  if (db == 0) db = quick ? 40000 : 871000;
  if (queries == 0) queries = quick ? 2000 : 20000;
  if (recall_queries <= 0 || recall_queries > queries) recall_queries = queries;
  EndToEndSizes e2e = EndToEndDefaults(quick, e2e_db, e2e_queries);
  if (e2e_spread >= 0) e2e.instance_spread = e2e_spread;
  const vpr::fs::path e2e_dir = vpr::fs::path(data) / "end-to-end";
  if (!cell_memory.empty()) {
    MeasureCellMemory(cell_memory, threads);
    return 0;
  }
  if (end_to_end) {
    PrintEndToEnd(MeasureEndToEnd(e2e, e2e_dir, threads));
    return 0;
  }
  const Rates rates = MeasureRates(threads);
  const ImageStages st = search_only ? ImageStages{} : MeasureImageStages(images, data, rates, quick, read_only);
  if (read_only) {
    PrintTables(rates, {});
    return 0;
  }

  std::vector<std::pair<std::string, std::string>> specs;
  for (const std::string& s : index_specs) {
    const size_t slash = s.find('/');
    specs.emplace_back(s.substr(0, slash), slash == std::string::npos ? s : s.substr(slash + 1));
  }
  if (index_specs.empty()) specs = DefaultSpecs(db);
  double exact_s = 0, rank_s = 0;
  const std::vector<IndexRow> idx =
      MeasureSearch(db, queries, recall_queries, specs, MeasureRates(threads), &exact_s, &rank_s);
  const std::vector<EndToEndRow> e2e_rows = search_only ? std::vector<EndToEndRow>{} : MeasureEndToEnd(e2e, e2e_dir, threads);
  PrintTables(rates, idx);
  PrintEndToEnd(e2e_rows);

  const double images_s = (kDbImages + kQueryImages) * st.pipe_fact + kDbImages * st.pipe_raw;
  const double common = images_s + st.fit_s + kQueryImages * rank_s;
  // The recall goal (issue 8): recall@50 >= 0.9 here and, when the end-to-end stage ran, image-level R@1
  // within 0.5 points of exact there for the same kind of index (EndToEndCounterpart).
  double approx_s = exact_s;
  std::string approx_name = e2e_rows.empty() ? "none meets recall 0.9: exact" : "none meets the recall goal: exact";
  for (const IndexRow& x : idx) {
    const EndToEndRow* e = EndToEndCounterpart(x.full_spec, e2e_rows);
    const bool e2e_ok = e2e_rows.empty() || (e && std::abs(e->recall[0] - e2e_rows[0].recall[0]) <= 0.005 + 1e-12);
    if (x.recall >= 0.9 && e2e_ok && x.full_build_s + x.full_search_s < approx_s) {
      approx_s = x.full_build_s + x.full_search_s;
      approx_name = x.full_spec + (e ? " (end to end as " + e->spec + ")" : "");
    }
  }
  std::printf("\ncell: describe %.0f s (%.0f images x %.1f ms + PCA sampling %.0f x %.1f ms), PCA fit %.0f s, "
              "ranking %.0f s, exact search %.0f s, best approximate index (%s): %s, %.0f s%s\n",
              images_s, kDbImages + kQueryImages, 1e3 * st.pipe_fact, kDbImages, 1e3 * st.pipe_raw, st.fit_s,
              kQueryImages * rank_s, exact_s,
              e2e_rows.empty() ? "recall@50 >= 0.9" : "recall@50 >= 0.9, end-to-end R@1 within 0.5 of exact",
              approx_name.c_str(), approx_s,
              search_only ? " (--search-only: describe and PCA fit not measured, counted as 0)" : "");
  std::printf("projected Pitts30K cell: %.1f min (approximate index), %.1f min (exact search)\n",
              (common + approx_s) / 60, (common + exact_s) / 60);
  return 0;
}
