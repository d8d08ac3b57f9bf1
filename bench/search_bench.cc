// Benchmark (a): exact flat L2 search against the machine's own sgemm rate and against faiss IndexFlatL2.
//
// All figures come from one run on the same data: random unit vectors (seeded), nq queries x ndb database
// vectors in d dimensions, top-k. The sgemm rate is OpenBLAS' own product of the same size (all threads, the
// whole nq x ndb x d product at once, best of --reps); our search's effective rate counts the same 2 nq ndb d
// flops, so the ratio says how close the search is to a bare matrix product (goal >= 0.8). faiss runs with the
// same thread count (OpenMP and OpenBLAS); faiss_time / our_time >= 1 means we are not slower.
#include <cblas.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <cmath>
#include <random>
#include <vector>

#include "search/flat_index.h"
#include "search/index.h"
#include "util/blas.h"
#include "util/thread_pool.h"

#if VPRBENCH_HAVE_FAISS
#include "search/faiss_index.h"
#endif

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// n random unit vectors; rows are generated in blocks of 1024 with their own seeds, so the data do not
// depend on the thread count.
std::vector<float> RandomUnit(int64_t n, int d, uint64_t seed, int threads) {
  std::vector<float> x(static_cast<size_t>(n * d));
  const int64_t block = 1024;
  vpr::ParallelFor(static_cast<size_t>((n + block - 1) / block), threads, [&](size_t b, int) {
    std::mt19937_64 rng(seed * 1000003u + b);
    std::normal_distribution<float> g(0.0f, 1.0f);
    for (int64_t i = static_cast<int64_t>(b) * block; i < std::min(n, static_cast<int64_t>(b + 1) * block); ++i) {
      float* row = x.data() + i * d;
      double s = 0;
      for (int j = 0; j < d; ++j) {
        row[j] = g(rng);
        s += double(row[j]) * row[j];
      }
      const float inv = static_cast<float>(1.0 / std::sqrt(s));
      for (int j = 0; j < d; ++j) row[j] *= inv;
    }
  });
  return x;
}

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Best wall time over the rounds, and the process CPU time of that round (all threads; spinning BLAS threads
// count too). Other processes on a shared machine inflate wall times, hence best-of and interleaved rounds.
struct Timing {
  double wall = 1e300;
  double cpu = 0.0;
  void Add(double w, double c) {
    if (w < wall) {
      wall = w;
      cpu = c;
    }
  }
};

template <typename F>
void TimeOnce(Timing& t, F&& f) {
  const double c0 = CpuSeconds();
  const auto t0 = Clock::now();
  f();
  const double w = Seconds(t0, Clock::now());
  t.Add(w, CpuSeconds() - c0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_search: exact flat L2 search vs sgemm and faiss (benchmark (a))"};
  int64_t nq = 5000, ndb = 50000;
  int dim = 1024, k = 200, threads = 0, reps = 3;
  int64_t query_tile = vpr::FlatIndexOptions{}.query_tile, db_tile = vpr::FlatIndexOptions{}.db_tile;
  uint64_t seed = 1;
  bool skip_faiss = false, skip_gemm = false, skip_ours = false;
  app.add_option("--nq", nq, "queries")->check(CLI::PositiveNumber);
  app.add_option("--ndb", ndb, "database vectors")->check(CLI::PositiveNumber);
  app.add_option("--dim", dim, "dimension")->check(CLI::PositiveNumber);
  app.add_option("--k", k, "neighbours per query")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "threads for every contender (0 = all cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--reps", reps, "repetitions (best time is reported)")->check(CLI::PositiveNumber);
  app.add_option("--query-tile", query_tile, "FlatIndexOptions.query_tile")->check(CLI::PositiveNumber);
  app.add_option("--db-tile", db_tile, "FlatIndexOptions.db_tile")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "data seed");
  app.add_flag("--skip-faiss", skip_faiss, "do not time faiss");
  app.add_flag("--skip-gemm", skip_gemm, "do not time the bare sgemm");
  app.add_flag("--skip-ours", skip_ours, "do not time FlatL2Index (for profiling the others)");
  CLI11_PARSE(app, argc, argv);

  threads = vpr::ResolveThreads(threads);
  const double flops = 2.0 * double(nq) * double(ndb) * double(dim);
  fmt::print("bench_search: nq {} ndb {} dim {} k {} threads {} reps {} tiles {}x{}\n", nq, ndb, dim, k, threads, reps,
             query_tile, db_tile);
  fmt::print("OpenBLAS core: {} ({})\n", vpr::BlasCoreName(), vpr::BlasConfig());

  const std::vector<float> db = RandomUnit(ndb, dim, seed, threads);
  const std::vector<float> q = RandomUnit(nq, dim, seed + 1, threads);

  vpr::FlatIndexOptions o;
  o.threads = threads;
  o.query_tile = query_tile;
  o.db_tile = db_tile;
  vpr::FlatL2Index flat(dim, o);
  flat.Add(db.data(), ndb);
#if VPRBENCH_HAVE_FAISS
  std::unique_ptr<vpr::FaissFlatIndex> faiss;
  if (!skip_faiss) {
    faiss = std::make_unique<vpr::FaissFlatIndex>(dim, threads);
    faiss->Add(db.data(), ndb);
  }
#endif
  std::vector<float> c;
  if (!skip_gemm) c.resize(static_cast<size_t>(nq * ndb));

  // Rounds interleave the contenders so that a burst of load on the machine hits all of them alike.
  Timing t_gemm, t_ours, t_faiss;
  vpr::SearchResult ours, theirs;
  for (int rep = 0; rep < reps; ++rep) {
    if (!skip_gemm) {
      // The same product as one OpenBLAS call on all threads: nq x ndb x dim.
      vpr::ScopedBlasThreads blas(threads);
      TimeOnce(t_gemm, [&] {
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(nq), static_cast<int>(ndb), dim, 1.0f,
                    q.data(), dim, db.data(), dim, 0.0f, c.data(), static_cast<int>(ndb));
      });
    }
    if (!skip_ours) TimeOnce(t_ours, [&] { ours = flat.Search(q.data(), nq, k); });
#if VPRBENCH_HAVE_FAISS
    if (faiss) TimeOnce(t_faiss, [&] { theirs = faiss->Search(q.data(), nq, k); });
#endif
  }

  auto rate = [&](const Timing& t) { return flops / t.wall * 1e-9; };
  if (!skip_gemm)
    fmt::print("sgemm (OpenBLAS, {} threads, {} x {} x {}): {:.3f} s (cpu {:.2f} s), {:.1f} GFLOP/s\n", threads, nq,
               ndb, dim, t_gemm.wall, t_gemm.cpu, rate(t_gemm));
  if (!skip_ours) fmt::print("FlatL2Index search: {:.3f} s (cpu {:.2f} s), effective {:.1f} GFLOP/s", t_ours.wall, t_ours.cpu,
             rate(t_ours));
  if (!skip_gemm && !skip_ours) fmt::print(", ratio to sgemm {:.3f} (goal >= 0.8)", rate(t_ours) / rate(t_gemm));
  if (!skip_ours) fmt::print("\n");
#if VPRBENCH_HAVE_FAISS
  if (faiss && !skip_ours) {
    // Agreement: fraction of our top-k ids that faiss also returns (near ties may swap at the k-th place).
    int64_t same = 0;
    for (int64_t i = 0; i < nq; ++i) {
      std::vector<int64_t> a(ours.labels.begin() + i * k, ours.labels.begin() + (i + 1) * k);
      std::vector<int64_t> b(theirs.labels.begin() + i * k, theirs.labels.begin() + (i + 1) * k);
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      std::vector<int64_t> both;
      std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
      same += static_cast<int64_t>(both.size());
    }
    fmt::print("faiss IndexFlatL2 search ({} threads): {:.3f} s (cpu {:.2f} s), effective {:.1f} GFLOP/s\n", threads,
               t_faiss.wall, t_faiss.cpu, rate(t_faiss));
    fmt::print("faiss_time / our_time = {:.3f} (goal >= 1); top-{} id agreement {:.6f}\n", t_faiss.wall / t_ours.wall,
               k, double(same) / double(nq * k));
  }
#else
  fmt::print("faiss: not built (VPRBENCH_HAVE_FAISS off)\n");
#endif
  return 0;
}
