#include "synth/masks.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <unordered_map>

#include "synth/rng.h"
#include "util/error.h"

namespace vpr::synth {

namespace {

constexpr int kMaxAttempts = 50;

struct Visible {
  int id = 0;
  EntityKind kind = EntityKind::kObject;
  int count = 0;
  int rmin = 0, rmax = 0;
};

// Masks of one draw, before shuffling.
class Builder {
 public:
  Builder(int h, int w) : h_(h), w_(w) {}
  // Adds the mask of the pixels where pred(pixel index) holds; empty masks are not added (SAM never writes
  // them). Returns the area.
  template <typename Pred>
  int Add(Pred pred, std::string provenance) {
    const size_t plane = static_cast<size_t>(h_) * w_;
    const size_t base = bits_.size();
    bits_.resize(base + plane);
    int area = 0;
    for (size_t p = 0; p < plane; ++p)
      if (pred(p)) {
        bits_[base + p] = 1;
        ++area;
      }
    if (area == 0) {
      bits_.resize(base);
      return 0;
    }
    prov_.push_back(std::move(provenance));
    return area;
  }
  size_t count() const { return prov_.size(); }
  MaskSet Finish(Rng& rng) {
    MaskSet m;
    m.height = h_;
    m.width = w_;
    const size_t plane = static_cast<size_t>(h_) * w_;
    std::vector<size_t> order(prov_.size());
    std::iota(order.begin(), order.end(), 0);
    rng.Shuffle(order);  // SAM's output order carries no meaning
    m.bits.resize(bits_.size());
    for (size_t s = 0; s < order.size(); ++s) {
      std::copy_n(bits_.begin() + order[s] * plane, plane, m.bits.begin() + s * plane);
      m.provenance.push_back(prov_[order[s]]);
    }
    for (size_t s = 0; s < order.size(); ++s) {
      MaskMeta meta = DeriveMaskMeta(m.mask(s), h_, w_);
      meta.predicted_iou = rng.Uniform(0.88, 1.0);
      meta.stability_score = rng.Uniform(0.92, 1.0);
      m.meta.push_back(meta);
    }
    return m;
  }

 private:
  int h_, w_;
  std::vector<uint8_t> bits_;
  std::vector<std::string> prov_;
};

MaskSet Draw(const World& world, const View& view, const std::vector<int>& labels, Rng& r) {
  const SynthOptions& o = world.opts;
  const int h = o.SamHeight(), w = o.SamWidth();
  const size_t plane = static_cast<size_t>(h) * w;
  const Place& pl = world.places[view.place];
  const int min_px = o.min_mask_px;

  // Visible entities, by id.
  std::unordered_map<int, int> slot;
  std::vector<Visible> vis;
  for (size_t p = 0; p < plane; ++p) {
    auto [it, added] = slot.try_emplace(labels[p], static_cast<int>(vis.size()));
    const int row = static_cast<int>(p / w);
    if (added) {
      Visible v;
      v.id = labels[p];
      v.kind = world.entities[v.id].kind;
      v.rmin = v.rmax = row;
      vis.push_back(v);
    }
    Visible& v = vis[it->second];
    ++v.count;
    v.rmin = std::min(v.rmin, row);
    v.rmax = std::max(v.rmax, row);
  }
  std::sort(vis.begin(), vis.end(), [](const Visible& a, const Visible& b) { return a.id < b.id; });
  auto find = [&](int id) -> const Visible* {
    auto it = std::lower_bound(vis.begin(), vis.end(), id, [](const Visible& v, int x) { return v.id < x; });
    return it != vis.end() && it->id == id ? &*it : nullptr;
  };
  const int sky = pl.sky, ground = pl.ground;
  auto is = [&](int id) { return [&labels, id](size_t p) { return labels[p] == id; }; };
  auto col = [w](size_t p) { return static_cast<int>(p % w); };

  Builder b(h, w);
  switch (view.edge) {
    case Edge::kM1:
      b.Add([](size_t) { return true; }, "frame");
      return b.Finish(r);
    case Edge::kM2:
      if (b.Add(is(sky), "sky") == 0 || b.Add([&](size_t p) { return labels[p] != sky; }, "rest") == 0) {
        b = Builder(h, w);  // no sky visible: top third / rest
        b.Add([&](size_t p) { return p < plane / 3; }, "top");
        b.Add([&](size_t p) { return p >= plane / 3; }, "rest");
      }
      return b.Finish(r);
    case Edge::kM3: {
      int n = b.Add(is(sky), "sky") > 0;
      n += b.Add([&](size_t p) { return labels[p] != sky && labels[p] != ground; }, "middle") > 0;
      n += b.Add(is(ground), "ground") > 0;
      if (n != 3) {
        b = Builder(h, w);
        for (int k = 0; k < 3; ++k)
          b.Add([&](size_t p) { return static_cast<int>(p * 3 / plane) == k; }, fmt::format("third{}", k));
      }
      return b.Finish(r);
    }
    case Edge::kM4: {
      std::vector<int> candidates;
      for (const auto& v : vis)
        if (v.kind == EntityKind::kObject && v.count >= min_px) candidates.push_back(v.id);
      if (!candidates.empty()) {
        const int obj = candidates[r.Index(candidates.size())];
        int n = b.Add(is(sky), "sky") > 0;
        n += b.Add(is(ground), "ground") > 0;
        n += b.Add(is(obj), fmt::format("object:{}", obj)) > 0;
        n += b.Add([&](size_t p) { return labels[p] != sky && labels[p] != ground && labels[p] != obj; }, "middle") > 0;
        if (n == 4) return b.Finish(r);
      }
      b = Builder(h, w);  // fallback: sky, ground, left / right half of the middle
      const int cut = static_cast<int>(r.Uniform(0.35, 0.65) * w);
      b.Add(is(sky), "sky");
      b.Add(is(ground), "ground");
      b.Add([&](size_t p) { return labels[p] != sky && labels[p] != ground && col(p) < cut; }, "middle_left");
      b.Add([&](size_t p) { return labels[p] != sky && labels[p] != ground && col(p) >= cut; }, "middle_right");
      return b.Finish(r);
    }
    case Edge::kCollinear: {
      // Vertical stripes spanning the full height: every centroid has row (h - 1) / 2.
      const int k = r.Int(4, 6);
      std::vector<uint64_t> cuts;
      for (;;) {
        cuts = r.Sample(static_cast<uint64_t>(w - 3), k - 1);
        for (auto& c : cuts) c += 2;
        bool ok = cuts.front() >= 2 && static_cast<int>(cuts.back()) <= w - 2;
        for (size_t i = 1; i < cuts.size(); ++i) ok = ok && cuts[i] - cuts[i - 1] >= 2;
        if (ok) break;
      }
      std::vector<int> bounds = {0};
      for (auto c : cuts) bounds.push_back(static_cast<int>(c));
      bounds.push_back(w);
      for (int s = 0; s < k; ++s)
        b.Add([&](size_t p) { return col(p) >= bounds[s] && col(p) < bounds[s + 1]; }, fmt::format("stripe{}", s));
      return b.Finish(r);
    }
    default:
      break;
  }

  // ---- the ordinary SAM-like set ----
  // Background: sky and ground (split at a random column with p_split_background), buildings.
  auto background = [&](int id, const char* name) {
    const Visible* v = find(id);
    const double u = r.Uniform();
    const int cut = static_cast<int>(r.Uniform(0.3, 0.7) * w);
    if (!v || v->count < min_px) return;
    if (u < o.p_split_background) {
      int left = 0;
      for (size_t p = 0; p < plane; ++p) left += labels[p] == id && col(p) < cut;
      if (left >= min_px && v->count - left >= min_px) {
        b.Add([&](size_t p) { return labels[p] == id && col(p) < cut; }, fmt::format("{}_left", name));
        b.Add([&](size_t p) { return labels[p] == id && col(p) >= cut; }, fmt::format("{}_right", name));
        return;
      }
    }
    b.Add(is(id), name);
  };
  background(sky, "sky");
  background(ground, "ground");
  for (const auto& v : vis)
    if (v.kind == EntityKind::kBuilding && v.count >= min_px) b.Add(is(v.id), fmt::format("building:{}", v.id));

  // Objects: whole visible region (dropped with p_drop), upper-half part with p_part.
  auto is_sign = [&](int id) { return id == view.sign[0] || id == view.sign[1]; };
  std::vector<int> kept;
  for (const auto& v : vis) {
    if (v.kind != EntityKind::kObject) continue;
    const double u_drop = r.Uniform(), u_part = r.Uniform();
    if (is_sign(v.id)) {
      b.Add(is(v.id), fmt::format("{}:{}", v.id == view.sign[0] ? "sign_outer" : "sign_inner", v.id));
      continue;
    }
    if (v.count < min_px || u_drop < o.p_drop) continue;
    b.Add(is(v.id), fmt::format("object:{}", v.id));
    kept.push_back(v.id);
    if (u_part < o.p_part) {
      const int mid = (v.rmin + v.rmax + 1) / 2;
      int part = 0;
      for (size_t p = 0; p < plane; ++p) part += labels[p] == v.id && static_cast<int>(p / w) < mid;
      if (part >= min_px && part < v.count)
        b.Add([&](size_t p) { return labels[p] == v.id && static_cast<int>(p / w) < mid; },
              fmt::format("part:{}", v.id));
    }
  }
  // Merge of two touching kept objects (4-neighbourhood), with p_merge per image.
  if (r.Uniform() < o.p_merge && kept.size() >= 2) {
    std::set<std::pair<int, int>> pairs;
    auto kept_obj = [&](int id) { return std::binary_search(kept.begin(), kept.end(), id); };
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int a = labels[static_cast<size_t>(y) * w + x];
        if (!kept_obj(a)) continue;
        for (const int nb : {x + 1 < w ? labels[static_cast<size_t>(y) * w + x + 1] : a,
                             y + 1 < h ? labels[static_cast<size_t>(y + 1) * w + x] : a})
          if (nb != a && kept_obj(nb)) pairs.emplace(std::min(a, nb), std::max(a, nb));
      }
    if (!pairs.empty()) {
      auto it = pairs.begin();
      std::advance(it, static_cast<long>(r.Index(pairs.size())));
      const auto [a, c] = *it;
      b.Add([&, a = a, c = c](size_t p) { return labels[p] == a || labels[p] == c; }, fmt::format("merge:{}+{}", a, c));
    }
  }
  if (b.count() == 0) b.Add([](size_t) { return true; }, "frame");
  return b.Finish(r);
}

// Attempt passes the Delaunay screening (SPEC 2 step 3 needs a well-defined triangulation to compare
// implementations): no unintended duplicate centroids and no near-degenerate configuration.
bool Acceptable(const World& world, const View& view, MaskSet& m) {
  const size_t S = m.count();
  if (view.edge == Edge::kDupCentroid) {
    for (size_t s = 0; s < S; ++s) {
      if (m.provenance[s].rfind("sign_outer:", 0) == 0) m.dup_pair[0] = static_cast<int>(s);
      if (m.provenance[s].rfind("sign_inner:", 0) == 0) m.dup_pair[1] = static_cast<int>(s);
    }
    if (m.dup_pair[0] < 0 || m.dup_pair[1] < 0) return false;
  }
  if (S <= 3 || view.edge == Edge::kCollinear) return true;
  auto c = MaskCentroids(m.bits.data(), S, m.height, m.width);
  if (view.edge == Edge::kDupCentroid) {
    if (c[m.dup_pair[0]] != c[m.dup_pair[1]]) return false;
    c.erase(c.begin() + std::max(m.dup_pair[0], m.dup_pair[1]));
  }
  auto sorted = c;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return false;
  if (static_cast<int>(S) > world.opts.degeneracy_check_max_masks) return true;
  return !DelaunayDegenerate(c);
}

}  // namespace

MaskSet MakeMasks(const World& world, const View& view, const std::vector<int>& labels) {
  const int split = view.split == 'r' ? 0 : 1;
  MaskSet m;
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    Rng r(world.opts.seed, "masks", split, static_cast<uint64_t>(view.serial), static_cast<uint64_t>(attempt));
    m = Draw(world, view, labels, r);
    m.attempts = attempt + 1;
    if (Acceptable(world, view, m)) return m;
  }
  m.degenerate = true;
  return m;
}

std::vector<std::array<double, 2>> MaskCentroids(const uint8_t* bits, size_t count, int height, int width) {
  std::vector<std::array<double, 2>> out(count);
  const size_t plane = static_cast<size_t>(height) * width;
  for (size_t s = 0; s < count; ++s) {
    // Integer sums are exact in double (< 2^53), so the quotient is the correctly rounded mean, as numpy's.
    double sx = 0, sy = 0, n = 0;
    const uint8_t* m = bits + s * plane;
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c)
        if (m[static_cast<size_t>(r) * width + c]) {
          sx += c;
          sy += r;
          n += 1;
        }
    out[s] = {n > 0 ? sx / n : 0.0, n > 0 ? sy / n : 0.0};
  }
  return out;
}

bool DelaunayDegenerate(const std::vector<std::array<double, 2>>& points, double tol) {
  const size_t n = points.size();
  if (n < 3) return false;
  double x0 = points[0][0], x1 = x0, y0 = points[0][1], y1 = y0;
  for (const auto& p : points) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]);
    y1 = std::max(y1, p[1]);
  }
  const double extent = std::max(x1 - x0, y1 - y0);
  if (extent <= 0) return true;
  std::vector<double> px(n), py(n);
  for (size_t i = 0; i < n; ++i) {
    px[i] = (points[i][0] - x0) / extent;
    py[i] = (points[i][1] - y0) / extent;
  }
  std::vector<double> dist(n * n);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j) dist[i * n + j] = std::hypot(px[i] - px[j], py[i] - py[j]);
  auto orient = [&](size_t a, size_t b, size_t c) {
    return (px[b] - px[a]) * (py[c] - py[a]) - (py[b] - py[a]) * (px[c] - px[a]);
  };
  // > 0 when d is inside the circle through a, b, c (counter-clockwise).
  auto incircle = [&](size_t a, size_t b, size_t c, size_t d) {
    const double ax = px[a] - px[d], ay = py[a] - py[d], bx = px[b] - px[d], by = py[b] - py[d];
    const double cx = px[c] - px[d], cy = py[c] - py[d];
    return (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay) +
           (cx * cx + cy * cy) * (ax * by - bx * ay);
  };
  // All collinear: no triangulation at all (the reference crashes, SPEC 2 step 3).
  {
    size_t far = 1;
    for (size_t i = 1; i < n; ++i)
      if (dist[i] > dist[far]) far = i;
    bool all = true;
    for (size_t i = 1; i < n && all; ++i) all = std::abs(orient(0, far, i)) <= tol * dist[far];
    if (all) return true;
  }
  // Near-collinear triples on the hull: the middle point is a vertex or not depending on rounding.
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (size_t k = j + 1; k < n; ++k) {
        const double L = std::max({dist[i * n + j], dist[i * n + k], dist[j * n + k]});
        if (std::abs(orient(i, j, k)) > tol * L) continue;
        // The two farthest points of the triple span its line.
        size_t a = i, b = j;
        if (dist[i * n + k] >= L) b = k;
        if (dist[j * n + k] >= L) a = j, b = k;
        bool pos = false, neg = false;
        for (size_t m = 0; m < n; ++m) {
          const double om = orient(a, b, m);
          if (om > tol * dist[a * n + b]) pos = true;
          if (om < -tol * dist[a * n + b]) neg = true;
        }
        if (!(pos && neg)) return true;
      }
  // Near-co-circular quadruples on an empty circle: the shared diagonal of two triangles is ambiguous.
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (size_t k = j + 1; k < n; ++k)
        for (size_t l = k + 1; l < n; ++l) {
          const double L = std::max({dist[i * n + j], dist[i * n + k], dist[i * n + l], dist[j * n + k],
                                     dist[j * n + l], dist[k * n + l]});
          if (std::abs(incircle(i, j, k, l)) > tol * L * L * L) continue;
          // Circle through the best-conditioned triple of the four, oriented counter-clockwise.
          const std::array<std::array<size_t, 3>, 4> triples{{{i, j, k}, {i, j, l}, {i, k, l}, {j, k, l}}};
          auto t = triples[0];
          for (const auto& c : triples)
            if (std::abs(orient(c[0], c[1], c[2])) > std::abs(orient(t[0], t[1], t[2]))) t = c;
          if (orient(t[0], t[1], t[2]) < 0) std::swap(t[1], t[2]);
          if (std::abs(orient(t[0], t[1], t[2])) <= tol * L) continue;  // a collinear triple (handled above)
          bool occupied = false;
          for (size_t m = 0; m < n && !occupied; ++m) {
            if (m == i || m == j || m == k || m == l) continue;
            const double Lm = std::max({L, dist[m * n + t[0]], dist[m * n + t[1]], dist[m * n + t[2]]});
            occupied = incircle(t[0], t[1], t[2], m) > tol * Lm * Lm * Lm;
          }
          if (!occupied) return true;
        }
  return false;
}

}  // namespace vpr::synth
