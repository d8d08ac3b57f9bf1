#include "segments/adjacency.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "util/error.h"

namespace vpr {

namespace {

// Over the nonzero pixels of one h x w mask: their count and the sums of their rows and of their columns.
struct PixelSums {
  int64_t n = 0, rows = 0, cols = 0;
};

PixelSums MaskPixelSums(const uint8_t* m, int h, int w) {
  // Per-column counters over blocks of up to 255 rows, bytes and 16-bit words, so that the inner loop is
  // branch-free and vectorises; empty rows (most rows of most masks) are skipped. Over a block, count[c] is
  // the pixels of column c and weighted[c] the sum of their row offsets k < 255 (at most 32,385).
  constexpr int kBlock = 255;
  std::vector<uint8_t> count(w);
  std::vector<uint16_t> weighted(w);
  PixelSums sums;
  for (int r0 = 0; r0 < h; r0 += kBlock) {
    const int rows = std::min(kBlock, h - r0);
    std::fill(count.begin(), count.end(), 0);
    std::fill(weighted.begin(), weighted.end(), 0);
    for (int k = 0; k < rows; ++k) {
      const uint8_t* row = m + static_cast<size_t>(r0 + k) * w;
      if (!AnyNonzero(row, w)) continue;
      for (int c = 0; c < w; ++c) {
        const uint8_t on = row[c] != 0;
        count[c] += on;
        weighted[c] += static_cast<uint16_t>(on * k);
      }
    }
    for (int c = 0; c < w; ++c) {
      sums.n += count[c];
      sums.cols += static_cast<int64_t>(c) * count[c];
      sums.rows += static_cast<int64_t>(r0) * count[c] + weighted[c];
    }
  }
  return sums;
}

}  // namespace

Point2 MaskCentroid(const uint8_t* mask, int height, int width) {
  // Integer sums are exact, so mean = sum / count is the correctly rounded value numpy computes.
  const PixelSums p = MaskPixelSums(mask, height, width);
  if (p.n == 0) return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  const double n = static_cast<double>(p.n);
  return {static_cast<double>(p.cols) / n, static_cast<double>(p.rows) / n};
}

std::vector<Point2> MaskCentroids(const ImageMasks& masks) {
  std::vector<Point2> out(masks.count());
  for (size_t s = 0; s < masks.count(); ++s) out[s] = MaskCentroid(masks.mask(s), masks.height, masks.width);
  return out;
}

namespace {

// Path graph along a line: order by (x, y, index), connect consecutive masks.
BoolMatrix CollinearPath(const std::vector<Point2>& p) {
  const int n = static_cast<int>(p.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (p[a].x != p[b].x) return p[a].x < p[b].x;
    if (p[a].y != p[b].y) return p[a].y < p[b].y;
    return a < b;
  });
  BoolMatrix A = BoolMatrix::Identity(n);
  for (int k = 0; k + 1 < n; ++k) {
    A.at(order[k], order[k + 1]) = 1;
    A.at(order[k + 1], order[k]) = 1;
  }
  return A;
}

// True when every centroid lies on one line (within a relative tolerance), or all coincide.
bool AllCollinear(const std::vector<Point2>& p) {
  size_t far = 0;
  double best = 0;
  for (size_t i = 1; i < p.size(); ++i) {
    const double d = std::hypot(p[i].x - p[0].x, p[i].y - p[0].y);
    if (d > best) best = d, far = i;
  }
  if (best == 0) return true;
  const double dx = p[far].x - p[0].x, dy = p[far].y - p[0].y;
  for (const Point2& q : p) {
    const double cross = dx * (q.y - p[0].y) - dy * (q.x - p[0].x);
    if (std::abs(cross) / best > 1e-9 * std::max(1.0, best)) return false;
  }
  return true;
}

struct QhullRun {
  int exitcode = 0;
  std::string message;
  std::vector<std::vector<int>> simplices;  // lower-Delaunay facets (point ids)
  std::vector<char> is_vertex;
};

QhullRun RunQhull(const std::vector<Point2>& p) {
  QhullRun run;
  std::vector<coordT> coords(p.size() * 2);
  for (size_t i = 0; i < p.size(); ++i) {
    coords[2 * i] = p[i].x;
    coords[2 * i + 1] = p[i].y;
  }
  char* errbuf = nullptr;
  size_t errlen = 0;
  FILE* errfile = open_memstream(&errbuf, &errlen);
  qhT qh_qh;
  qhT* qh = &qh_qh;
  QHULL_LIB_CHECK
  qh_zero(qh, errfile);
  // scipy.spatial.Delaunay: "Qbb Qc Qz Q12" plus the required "Qt".
  char cmd[] = "qhull d Qbb Qc Qz Q12 Qt";
  run.exitcode = qh_new_qhull(qh, 2, static_cast<int>(p.size()), coords.data(), False, cmd, nullptr, errfile);
  if (run.exitcode == 0) {
    run.is_vertex.assign(p.size(), 0);
    facetT* facet;
    vertexT *vertex, **vertexp;
    FORALLfacets {
      if (facet->upperdelaunay) continue;
      std::vector<int> ids;
      FOREACHvertex_(facet->vertices) {
        const int id = qh_pointid(qh, vertex->point);
        if (id >= 0 && id < static_cast<int>(p.size())) {
          ids.push_back(id);
          run.is_vertex[id] = 1;
        }
      }
      run.simplices.push_back(std::move(ids));
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fclose(errfile);
  if (errbuf) {
    run.message.assign(errbuf, errlen);
    std::free(errbuf);
  }
  return run;
}

std::string FirstLine(const std::string& s) {
  const size_t k = s.find_first_not_of(" \n");
  if (k == std::string::npos) return "";
  const size_t e = s.find('\n', k);
  return s.substr(k, e == std::string::npos ? std::string::npos : e - k);
}

}  // namespace

Adjacency DelaunayAdjacency(const std::vector<Point2>& c, const AdjacencyOptions& options, const std::string& context) {
  const int n = static_cast<int>(c.size());
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(c[i].x) || !std::isfinite(c[i].y))
      ThrowInput("{}: mask {} has no pixels (an empty mask has no centroid)", context, i);
  Adjacency adj;
  adj.A = BoolMatrix(n);
  if (n == 0) return adj;
  if (n <= 3) {
    if (options.small_rule == SmallImageRule::kCode) {
      // func_vpr.nbrMasksAGGFastSingle: columns {0, 1} (or {0}) for every row, no expansion.
      for (int v = 0; v < n; ++v) {
        adj.A.at(v, 0) = 1;
        if (n > 1) adj.A.at(v, 1) = 1;
      }
      adj.expand = false;
    } else {
      std::fill(adj.A.v.begin(), adj.A.v.end(), 1);
    }
    return adj;
  }
  const QhullRun run = RunQhull(c);
  if (run.exitcode != 0) {
    if (AllCollinear(c)) {
      adj.A = CollinearPath(c);
      adj.collinear_fallback = true;
      return adj;
    }
    ThrowInput("{}: Qhull failed to triangulate {} mask centroids: {}", context, n, FirstLine(run.message));
  }
  adj.delaunay_used = true;
  for (int v = 0; v < n; ++v) adj.A.at(v, v) = 1;
  for (const auto& s : run.simplices)
    for (int a : s)
      for (int b : s) adj.A.at(a, b) = 1;
  for (int v = 0; v < n; ++v)
    if (!run.is_vertex[v]) adj.coplanar.push_back(v);
  return adj;
}

BoolMatrix OrderAdjacency(const Adjacency& adj, int order) {
  if (order <= 0) return BoolMatrix::Identity(adj.A.n);
  if (!adj.expand) return adj.A;
  return MatrixPowerBool(adj.A, order);
}

}  // namespace vpr
