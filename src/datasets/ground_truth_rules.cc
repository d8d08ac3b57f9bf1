#include "datasets/ground_truth_rules.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "util/error.h"
#include "util/natsort.h"
#include "util/strings.h"

namespace vpr {
namespace {

struct CellKey {
  std::array<int64_t, 3> c{};
  bool operator==(const CellKey& o) const { return c == o.c; }
};
struct CellHash {
  size_t operator()(const CellKey& k) const {
    uint64_t h = 1469598103934665603ull;
    for (int64_t v : k.c) h = (h ^ static_cast<uint64_t>(v)) * 1099511628211ull;
    return static_cast<size_t>(h);
  }
};

void CheckFinite(const Points& p, std::string_view what, const char* side) {
  for (size_t i = 0; i < p.xyz.size(); ++i)
    if (!std::isfinite(p.xyz[i]))
      ThrowInput("{}: {} point {} has a non-finite coordinate ({})", what, side, i / p.dim, p.xyz[i]);
}

}  // namespace

std::vector<std::vector<int64_t>> RadiusNeighbors(const Points& db, const Points& q, double radius,
                                                  std::string_view what) {
  if (db.dim != q.dim || db.dim < 1 || db.dim > 3)
    Throw("{}: radius search needs 1-3 dimensional points of the same dimension (database {}, queries {})", what,
          db.dim, q.dim);
  if (!(radius >= 0) || !std::isfinite(radius)) ThrowConfig("{}: radius must be >= 0, got {}", what, radius);
  CheckFinite(db, what, "database");
  CheckFinite(q, what, "query");
  const int dim = db.dim;
  // Cell size = radius (every neighbour is in the 3^dim cells around the query's cell), enlarged when the
  // coordinates are so large that cell indices would overflow.
  double max_abs = 0.0;
  for (double v : db.xyz) max_abs = std::max(max_abs, std::abs(v));
  for (double v : q.xyz) max_abs = std::max(max_abs, std::abs(v));
  const double cell = std::max({radius, max_abs / 1e15, 1e-300});
  auto key_of = [&](const double* p) {
    CellKey k;
    for (int d = 0; d < dim; ++d) k.c[d] = static_cast<int64_t>(std::floor(p[d] / cell));
    return k;
  };
  std::unordered_map<CellKey, std::vector<int64_t>, CellHash> grid;
  grid.reserve(db.size());
  for (size_t i = 0; i < db.size(); ++i) grid[key_of(db.at(i))].push_back(static_cast<int64_t>(i));

  const double r2 = radius * radius;
  std::vector<std::vector<int64_t>> out(q.size());
  const int span = dim == 1 ? 3 : (dim == 2 ? 9 : 27);
  for (size_t i = 0; i < q.size(); ++i) {
    const double* p = q.at(i);
    const CellKey base = key_of(p);
    auto& row = out[i];
    for (int s = 0; s < span; ++s) {
      CellKey k = base;
      int t = s;
      for (int d = 0; d < dim; ++d) {
        k.c[d] += t % 3 - 1;
        t /= 3;
      }
      auto it = grid.find(k);
      if (it == grid.end()) continue;
      for (int64_t j : it->second) {
        const double* b = db.at(static_cast<size_t>(j));
        double d2 = 0.0;
        for (int d = 0; d < dim; ++d) {
          const double diff = p[d] - b[d];
          d2 += diff * diff;
        }
        if (d2 <= r2) row.push_back(j);
      }
    }
    std::sort(row.begin(), row.end());
  }
  return out;
}

std::pair<double, double> VgUtm(std::string_view name) {
  const size_t slash = name.find_last_of('/');
  const std::string_view base = slash == std::string_view::npos ? name : name.substr(slash + 1);
  const std::vector<std::string> f = Split(base, '@');
  if (f.size() < 3)
    ThrowInput("image '{}' is not a VG-style name '@easting@northing@...' (found {} '@' fields)", name, f.size());
  const std::string what_e = fmt::format("easting (field 1) of image '{}'", name);
  const std::string what_n = fmt::format("northing (field 2) of image '{}'", name);
  return {ParseDouble(f[1], what_e), ParseDouble(f[2], what_n)};
}

Points VgUtmPoints(const std::vector<std::string>& names, std::string_view what) {
  Points p;
  p.dim = 2;
  p.xyz.reserve(names.size() * 2);
  for (const auto& n : names) {
    try {
      const auto [e, no] = VgUtm(n);
      p.xyz.push_back(e);
      p.xyz.push_back(no);
    } catch (const Error& e) {
      ThrowInput("{}: {}", what, e.what());
    }
  }
  return p;
}

std::vector<std::vector<int64_t>> FrameWindow(size_t nq, size_t ndb, int64_t r) {
  if (r < 0) ThrowConfig("frame window: r must be >= 0, got {}", r);
  std::vector<std::vector<int64_t>> out(nq);
  for (size_t i = 0; i < nq; ++i) {
    const int64_t lo = std::max<int64_t>(0, static_cast<int64_t>(i) - r);
    const int64_t hi = std::min<int64_t>(static_cast<int64_t>(ndb) - 1, static_cast<int64_t>(i) + r);
    for (int64_t j = lo; j <= hi; ++j) out[i].push_back(j);
  }
  return out;
}

std::vector<size_t> NaturalOrder(const std::vector<std::string>& names) {
  std::vector<size_t> order(names.size());
  std::iota(order.begin(), order.end(), 0);
  // Stable, like natsort's index_natsorted (Python's sort is stable).
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return NaturalCompare(names[a], names[b]) < 0; });
  return order;
}

std::vector<std::vector<int64_t>> Reindex(const std::vector<std::vector<int64_t>>& rows,
                                          const std::vector<size_t>& q_order, const std::vector<size_t>& db_order,
                                          std::string_view what) {
  if (rows.size() != q_order.size())
    Throw("{}: {} ground-truth rows for {} queries", what, rows.size(), q_order.size());
  std::vector<int64_t> db_new(db_order.size());
  for (size_t n = 0; n < db_order.size(); ++n) db_new[db_order[n]] = static_cast<int64_t>(n);
  std::vector<std::vector<int64_t>> out(rows.size());
  for (size_t n = 0; n < q_order.size(); ++n) {
    const auto& src = rows[q_order[n]];
    auto& dst = out[n];
    dst.reserve(src.size());
    for (int64_t d : src) {
      if (d < 0 || d >= static_cast<int64_t>(db_new.size()))
        ThrowInput("{}: query {} lists database index {}, outside [0, {})", what, q_order[n], d, db_new.size());
      dst.push_back(db_new[static_cast<size_t>(d)]);
    }
    std::sort(dst.begin(), dst.end());
  }
  return out;
}

void SortAndCheck(std::vector<std::vector<int64_t>>& rows, size_t ndb, std::string_view what) {
  for (size_t q = 0; q < rows.size(); ++q) {
    auto& r = rows[q];
    std::sort(r.begin(), r.end());
    for (int64_t d : r)
      if (d < 0 || d >= static_cast<int64_t>(ndb))
        ThrowInput("{}: query {} lists database index {}, outside [0, {})", what, q, d, ndb);
  }
}

}  // namespace vpr
