#include "synth/world.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "synth/rng.h"
#include "util/error.h"
#include "util/natsort.h"

namespace vpr::synth {

namespace {

// Object density from the requested masks per image. Measured on the presets (world.json reports the
// outcome): a view holds about kBackgroundMasks sky/ground/building masks plus about one mask per transient
// object, and every static object per W of strip adds about kMasksPerDensity masks (visible and kept objects,
// their parts and merges).
constexpr double kBackgroundMasks = 5.3;
constexpr double kMasksPerDensity = 1.15;
// Object sizes shrink with density so that occlusion stays comparable (sizes are the parity fixture's at
// 7 objects per W).
constexpr double kReferenceDensity = 7.0;

// Class directions: 0 sky, 1 ground, 2-3 facades, 4.. objects.
constexpr int kSkyClass = 0, kGroundClass = 1, kFacadeClass = 2, kFirstObjectClass = 4;

std::string FormatName(double east, double north, const std::string& dataset, char split, int serial, int digits) {
  return fmt::format("@{:09.3f}@{:09.3f}@{}@{}{:0{}d}@.jpg", east, north, dataset, split, serial, digits);
}

// (east, north) as a VG reader gets them: float fields 1 and 2 of the '@'-split name.
void ParseUtm(View& v) {
  const size_t a = v.name.find('@', 1);
  VPR_CHECK(a != std::string::npos, "bad synthetic name {}", v.name);
  v.east = std::strtod(v.name.c_str() + 1, nullptr);
  v.north = std::strtod(v.name.c_str() + a + 1, nullptr);
}

double Dist(const View& a, const View& b) { return std::hypot(a.east - b.east, a.north - b.north); }

}  // namespace

const char* EdgeName(Edge e) {
  switch (e) {
    case Edge::kNone: return "";
    case Edge::kM1: return "m1";
    case Edge::kM2: return "m2";
    case Edge::kM3: return "m3";
    case Edge::kM4: return "m4";
    case Edge::kDupCentroid: return "dupc";
    case Edge::kCollinear: return "collinear";
    case Edge::kNoPositives: return "nogt";
  }
  return "?";
}

bool Entity::Contains(double x, double y) const {
  if (x < x0 || x >= x1 || y < y0 || y >= y1) return false;
  if (shape == Shape::kRect) return true;
  const double ax = 0.5 * (x1 - x0), ay = 0.5 * (y1 - y0);
  const double dx = (x - (x0 + ax)) / ax, dy = (y - (y0 + ay)) / ay;
  return dx * dx + dy * dy <= 1.0;
}

World BuildWorld(const SynthOptions& opts) {
  opts.Check();
  World w;
  w.opts = opts;
  w.dim = opts.dim;
  const int D = opts.dim;
  const double W = opts.width, H = opts.height;
  const double s = W / 224.0;  // pixel quantities below are the fixture's at W = 224
  const std::string dataset = opts.DatasetName();
  w.m_per_px = kPositiveRadius / (kPositiveWidthFraction * W);

  // ---- prototypes and places: stream "world" ----
  Rng rng(opts.seed, "world");
  std::vector<double> cls(static_cast<size_t>(opts.classes) * D);
  for (int c = 0; c < opts.classes; ++c) rng.UnitVector(D, cls.data() + static_cast<size_t>(c) * D);
  std::vector<double> u(D);
  auto add_proto = [&](int c) {
    // A prototype near its class direction: normalize(class + spread * random unit).
    rng.UnitVector(D, u.data());
    const double* cd = cls.data() + static_cast<size_t>(c) * D;
    double n2 = 0;
    const size_t base = w.protos.size();
    w.protos.resize(base + D);
    for (int d = 0; d < D; ++d) {
      w.protos[base + d] = cd[d] + opts.proto_spread * u[d];
      n2 += w.protos[base + d] * w.protos[base + d];
    }
    const double inv = 1.0 / std::sqrt(n2);
    for (int d = 0; d < D; ++d) w.protos[base + d] *= inv;
    return static_cast<int>(base / D);
  };
  auto object_class = [&] { return kFirstObjectClass + static_cast<int>(rng.Index(opts.classes - kFirstObjectClass)); };
  // Unique facades and objects use the last `unique_classes` classes (0 = any facade or object class).
  auto unique_class = [&] {
    const int any = opts.classes - kFacadeClass;
    const int n = opts.unique_classes > 0 ? std::min(opts.unique_classes, any) : any;
    return opts.classes - n + static_cast<int>(rng.Index(n));
  };
  const int sky_proto = add_proto(kSkyClass);
  std::vector<int> tile_protos, facade_protos, object_protos;
  for (int k = 0; k < opts.ground_tiles; ++k) tile_protos.push_back(add_proto(kGroundClass));
  for (int k = 0; k < opts.shared_facades; ++k) facade_protos.push_back(add_proto(kFacadeClass + k % 2));
  // Common objects come in few kinds (variants of the first third of the object classes). Unique facades
  // and objects share a few other classes: a whole-image VLAD sums many of them in the same clusters, where
  // they blur, while a segment isolates one (what makes segment retrieval win in this world).
  const int common_classes = std::max(1, (opts.classes - kFirstObjectClass) / 3);
  for (int k = 0; k < opts.shared_objects; ++k) object_protos.push_back(add_proto(kFirstObjectClass + k % common_classes));
  w.num_shared_protos = w.num_protos();

  const double density =
      std::max(0.5, (opts.masks_per_image - kBackgroundMasks - opts.transients_per_view) / kMasksPerDensity);
  const double size_scale = std::min(1.0, std::sqrt(kReferenceDensity / density));
  const double jitter = 5.0 * s;
  const int n_db_places = (opts.db + opts.db_per_place - 1) / opts.db_per_place;
  const int n_nogt = opts.NumWithoutPositives();
  const int n_places = n_db_places + (n_nogt > 0 ? 1 : 0);
  std::vector<int> windows(n_places);
  for (int p = 0; p < n_places; ++p)
    windows[p] = p < n_db_places ? std::min(opts.db_per_place, opts.db - p * opts.db_per_place) : opts.db_per_place;

  auto add_entity = [&](Entity e) {
    w.entities.push_back(e);
    return static_cast<int>(w.entities.size()) - 1;
  };
  // Themes: places of one theme (p % themes) draw their common content from the same subsets of the shared
  // prototypes (a district's ground, facades and street furniture), so whole-image statistics of twin places
  // agree while their unique objects and arrangements differ.
  struct Theme {
    int tile = 0;
    std::vector<uint64_t> facades, objects;
  };
  const int n_themes = std::max(1, (n_places + opts.places_per_theme - 1) / opts.places_per_theme);
  std::vector<Theme> themes(n_themes);
  for (auto& t : themes) {
    t.tile = static_cast<int>(rng.Index(tile_protos.size()));
    const uint64_t nf = opts.places_per_theme > 1 ? std::max<uint64_t>(1, facade_protos.size() / 2) : facade_protos.size();
    const uint64_t no = opts.places_per_theme > 1 ? std::max<uint64_t>(1, object_protos.size() / 2) : object_protos.size();
    t.facades = rng.Sample(facade_protos.size(), nf);
    t.objects = rng.Sample(object_protos.size(), no);
  }
  for (int p = 0; p < n_places; ++p) {
    Place pl;
    pl.in_database = p < n_db_places;
    const Theme& theme = themes[p % n_themes];
    pl.length = (windows[p] - 1) * opts.window_stride * W + W + opts.query_shift_max * W + 2 * jitter;
    pl.y_sky = rng.Uniform(0.12, 0.28) * H;
    pl.y_ground = rng.Uniform(0.68, 0.82) * H;
    Entity e;
    e.place = p;
    e.kind = EntityKind::kSky;
    e.proto = sky_proto;
    pl.sky = add_entity(e);
    e.kind = EntityKind::kGround;
    e.proto = tile_protos[theme.tile];
    pl.ground = add_entity(e);
    // Buildings cover the facade band contiguously, with a margin of W on both sides of the strip.
    for (double x = -W; x < pl.length + W;) {
      Entity b;
      b.place = p;
      b.kind = EntityKind::kBuilding;
      b.x0 = x;
      b.x1 = x + rng.Uniform(0.5, 1.2) * W;
      const bool shared = rng.Bernoulli(opts.p_shared_facade);
      const uint64_t pick = theme.facades[rng.Index(theme.facades.size())];
      b.proto = shared ? facade_protos[pick] : add_proto(unique_class());
      pl.buildings.push_back(add_entity(b));
      x = b.x1;
    }
    const int n_obj = static_cast<int>(std::lround(density * (pl.length + 0.4 * W) / W));
    for (int k = 0; k < n_obj; ++k) {
      Entity o;
      o.place = p;
      o.kind = EntityKind::kObject;
      const double cx = rng.Uniform(-0.2 * W, pl.length + 0.2 * W);
      const double cy = rng.Uniform(0.1 * H, 0.95 * H);
      // Common objects (shared prototypes) are larger, unique ones smaller (the fixture's 1.2x / 0.6x).
      const bool shared = rng.Bernoulli(opts.p_shared_object);
      const double f = size_scale * (shared ? opts.shared_object_scale : opts.unique_object_scale);
      const double ow = rng.Uniform(0.07, 0.25) * W * f, oh = rng.Uniform(0.1, 0.4) * H * f;
      o.shape = rng.Bernoulli(0.55) ? Shape::kRect : Shape::kEllipse;
      const uint64_t pick = theme.objects[rng.Index(theme.objects.size())];
      o.proto = shared ? object_protos[pick] : add_proto(unique_class());
      o.x0 = cx - 0.5 * ow;
      o.x1 = cx + 0.5 * ow;
      o.y0 = cy - 0.5 * oh;
      o.y1 = cy + 0.5 * oh;
      pl.objects.push_back(add_entity(o));
    }
    rng.Shuffle(pl.objects);  // random z-order
    w.places.push_back(std::move(pl));
  }

  // ---- views: stream "views" ----
  Rng vr(opts.seed, "views");
  const int digits = std::max<int>(3, static_cast<int>(fmt::format("{}", std::max(opts.db, opts.queries)).size()));
  std::vector<View> db, qs;
  for (int p = 0; p < n_db_places; ++p)
    for (int k = 0; k < windows[p]; ++k) {
      View v;
      v.split = 'r';
      v.serial = static_cast<int>(db.size());
      v.place = p;
      v.window = k;
      v.x0 = k * opts.window_stride * W + vr.Uniform(-jitter, jitter);
      v.y0 = 0;
      db.push_back(v);
    }
  auto name_view = [&](View& v) {
    v.name = FormatName(500.0 + v.x0 * w.m_per_px, 1000.0 * (v.place + 1), dataset, v.split, v.serial, digits);
    ParseUtm(v);
  };
  for (auto& v : db) name_view(v);
  std::vector<int> q_places;
  for (int q = 0; q < opts.queries - n_nogt; ++q) q_places.push_back(q % n_db_places);
  for (int q = 0; q < n_nogt; ++q) q_places.push_back(n_db_places);
  vr.Shuffle(q_places);
  for (int q = 0; q < opts.queries; ++q) {
    View v;
    v.split = 'q';
    v.serial = q;
    v.place = q_places[q];
    // Shifted to the right of window k < last, the query overlaps windows k and k + 1 (two positives).
    v.window = static_cast<int>(vr.Index(std::max(1, windows[v.place] - 1)));
    if (opts.paired_queries) {  // query q looks at database view q (see SynthOptions::paired_queries)
      v.place = db[q].place;
      v.window = db[q].window;
    }
    const double base = v.window * opts.window_stride * W + vr.Uniform(-jitter, jitter);
    v.y0 = vr.Uniform(-7.0, 7.0) * (H / 168.0);
    // Shifted by t*W (30-80 % overlap with the window); t is redrawn while any database image of the place
    // is within 5 cm of the 25 m boundary, so the ground truth cannot depend on rounding.
    for (int attempt = 0;; ++attempt) {
      v.x0 = base + vr.Uniform(opts.query_shift_min, opts.query_shift_max) * W;
      name_view(v);
      bool borderline = false;
      for (const auto& d : db)
        if (d.place == v.place && std::abs(Dist(d, v) - kPositiveRadius) < 0.05) borderline = true;
      if (!borderline || attempt >= 100) break;
    }
    if (!w.places[v.place].in_database) v.edge = Edge::kNoPositives;
    qs.push_back(v);
  }

  // ---- transient objects: drawn per view, in serial order (database first) ----
  for (auto* views : {&db, &qs})
    for (auto& v : *views) {
      const int m = opts.transients_per_view > 0
                        ? vr.Int(0, static_cast<int>(std::lround(2 * opts.transients_per_view)))
                        : 0;
      for (int k = 0; k < m; ++k) {
        Entity o;
        o.place = v.place;
        o.kind = EntityKind::kObject;
        const double cx = v.x0 + vr.Uniform(0, W), cy = v.y0 + vr.Uniform(0.3 * H, 0.95 * H);
        const double ow = vr.Uniform(0.07, 0.25) * W * opts.transient_scale,
                     oh = vr.Uniform(0.1, 0.4) * H * opts.transient_scale;
        o.shape = vr.Bernoulli(0.55) ? Shape::kRect : Shape::kEllipse;
        o.proto = object_protos[vr.Index(object_protos.size())];
        o.x0 = cx - 0.5 * ow;
        o.x1 = cx + 0.5 * ow;
        o.y0 = cy - 0.5 * oh;
        o.y1 = cy + 0.5 * oh;
        v.transients.push_back(add_entity(o));
      }
    }

  // ---- edge cases ----
  std::vector<Edge> kinds;
  if (opts.edge_cases) kinds = {Edge::kM1, Edge::kM2, Edge::kM3, Edge::kM4, Edge::kDupCentroid};
  if (opts.with_collinear) kinds.push_back(Edge::kCollinear);
  auto assign = [&](std::vector<View>& views) {
    std::vector<int> eligible;
    for (const auto& v : views)
      if (v.edge == Edge::kNone) eligible.push_back(v.serial);
    const auto picks = vr.Sample(eligible.size(), kinds.size());
    std::vector<Edge> order = kinds;
    vr.Shuffle(order);
    for (size_t k = 0; k < picks.size(); ++k) views[eligible[picks[k]]].edge = order[k];
  };
  if (!kinds.empty()) {
    assign(db);
    assign(qs);
  }
  // Duplicate centroids: a rectangle and a concentric inner rectangle on top of everything, aligned to the
  // SAM pixel grid of that view so that the ring and the inner rectangle have bitwise-identical centroids.
  const int sw = opts.SamWidth(), sh = opts.SamHeight();
  const double sx = W / sw, sy = H / sh;
  // A later sign must not cover an earlier one (both views would lose their exact rectangles).
  std::vector<Entity> signs;
  for (auto* views : {&db, &qs})
    for (auto& v : *views) {
      if (v.edge != Edge::kDupCentroid) continue;
      const int rw = std::max(5, static_cast<int>(std::lround(vr.Uniform(0.14, 0.2) * sw)));
      const int rh = std::max(5, static_cast<int>(std::lround(vr.Uniform(0.18, 0.25) * sh)));
      const int mx = std::max(1, rw / 4), my = std::max(1, rh / 4);
      int c0 = 0, r0 = 0;
      for (int attempt = 0;; ++attempt) {
        c0 = vr.Int(sw / 8, std::max(sw / 8, 7 * sw / 8 - rw));
        r0 = vr.Int(3 * sh / 10, std::max(3 * sh / 10, 7 * sh / 10 - rh));
        const double ax0 = v.x0 + c0 * sx, ax1 = v.x0 + (c0 + rw) * sx;
        const double ay0 = v.y0 + r0 * sy, ay1 = v.y0 + (r0 + rh) * sy;
        bool overlaps = false;
        for (const Entity& o : signs)
          if (o.place == v.place && o.x0 < ax1 + sx && ax0 < o.x1 + sx && o.y0 < ay1 + sy && ay0 < o.y1 + sy)
            overlaps = true;
        if (!overlaps) break;
        if (attempt >= 1000) Throw("synth: no room for a duplicate-centroid sign in view {}{}", v.split, v.serial);
      }
      auto rect = [&](int ca, int cb, int ra, int rb) {  // SAM pixels [ca, cb) x [ra, rb)
        Entity e;
        e.place = v.place;
        e.kind = EntityKind::kObject;
        e.shape = Shape::kRect;
        e.x0 = v.x0 + ca * sx;
        e.x1 = v.x0 + cb * sx;
        e.y0 = v.y0 + ra * sy;
        e.y1 = v.y0 + rb * sy;
        e.proto = add_proto(object_class());
        const int id = add_entity(e);
        w.places[v.place].objects.push_back(id);
        return id;
      };
      v.sign[0] = rect(c0, c0 + rw, r0, r0 + rh);
      v.sign[1] = rect(c0 + mx, c0 + rw - mx, r0 + my, r0 + rh - my);
      signs.push_back(w.entities[v.sign[0]]);
    }

  // ---- cache order and ground truth ----
  auto by_name = [](const View& a, const View& b) { return NaturalLess(a.name, b.name); };
  std::sort(db.begin(), db.end(), by_name);
  std::sort(qs.begin(), qs.end(), by_name);
  w.positives.assign(qs.size(), {});
  for (size_t q = 0; q < qs.size(); ++q)
    for (size_t d = 0; d < db.size(); ++d)
      if (Dist(db[d], qs[q]) <= kPositiveRadius) w.positives[q].push_back(static_cast<int64_t>(d));
  w.db = std::move(db);
  w.queries = std::move(qs);
  return w;
}

std::vector<int> RenderLabels(const World& world, const View& view) {
  return RenderLabelsAt(world, view, world.opts.SamWidth(), world.opts.SamHeight());
}

std::vector<int> RenderLabelsAt(const World& world, const View& view, int sw, int sh) {
  const SynthOptions& o = world.opts;
  const double sx = static_cast<double>(o.width) / sw, sy = static_cast<double>(o.height) / sh;
  const Place& pl = world.places[view.place];
  std::vector<int> labels(static_cast<size_t>(sw) * sh);
  // Building of every column (the facade band is the same in every row).
  std::vector<int> column_building(sw);
  size_t b = 0;
  for (int c = 0; c < sw; ++c) {
    const double x = view.x0 + (c + 0.5) * sx;
    while (b + 1 < pl.buildings.size() && world.entities[pl.buildings[b]].x1 <= x) ++b;
    column_building[c] = pl.buildings[b];
  }
  for (int r = 0; r < sh; ++r) {
    const double y = view.y0 + (r + 0.5) * sy;
    int* row = labels.data() + static_cast<size_t>(r) * sw;
    if (y < pl.y_sky)
      std::fill(row, row + sw, pl.sky);
    else if (y >= pl.y_ground)
      std::fill(row, row + sw, pl.ground);
    else
      std::copy(column_building.begin(), column_building.end(), row);
  }
  auto paint = [&](int id) {
    const Entity& e = world.entities[id];
    const int c0 = std::max(0, static_cast<int>(std::floor((e.x0 - view.x0) / sx - 0.5)));
    const int c1 = std::min(sw - 1, static_cast<int>(std::ceil((e.x1 - view.x0) / sx - 0.5)));
    const int r0 = std::max(0, static_cast<int>(std::floor((e.y0 - view.y0) / sy - 0.5)));
    const int r1 = std::min(sh - 1, static_cast<int>(std::ceil((e.y1 - view.y0) / sy - 0.5)));
    for (int r = r0; r <= r1; ++r) {
      const double y = view.y0 + (r + 0.5) * sy;
      for (int c = c0; c <= c1; ++c)
        if (e.Contains(view.x0 + (c + 0.5) * sx, y)) labels[static_cast<size_t>(r) * sw + c] = id;
    }
  };
  for (int id : view.transients) paint(id);  // bottom to top: transients, then the place's objects
  for (int id : pl.objects) paint(id);
  return labels;
}

std::vector<int> PatchEntities(const World& world, const View& view) {
  const SynthOptions& o = world.opts;
  const int gh = o.GridH(), gw = o.GridW();
  const Place& pl = world.places[view.place];
  // Objects overlapping the view, top first.
  std::vector<int> visible;
  for (const auto* list : {&pl.objects, &view.transients})
    for (auto it = list->rbegin(); it != list->rend(); ++it) {
      const Entity& e = world.entities[*it];
      if (e.x1 > view.x0 && e.x0 < view.x0 + o.width && e.y1 > view.y0 && e.y0 < view.y0 + o.height)
        visible.push_back(*it);
    }
  std::vector<int> out(static_cast<size_t>(gh) * gw);
  for (int i = 0; i < gh; ++i)
    for (int j = 0; j < gw; ++j) {
      const double x = view.x0 + j * 14 + 7, y = view.y0 + i * 14 + 7;
      int id = -1;
      for (int v : visible)
        if (world.entities[v].Contains(x, y)) {
          id = v;
          break;
        }
      if (id < 0) {
        if (y < pl.y_sky)
          id = pl.sky;
        else if (y >= pl.y_ground)
          id = pl.ground;
        else {
          auto bt = std::upper_bound(pl.buildings.begin(), pl.buildings.end(), x,
                                     [&](double xv, int bid) { return xv < world.entities[bid].x1; });
          id = bt == pl.buildings.end() ? pl.buildings.back() : *bt;
        }
      }
      out[static_cast<size_t>(i) * gw + j] = id;
    }
  return out;
}

}  // namespace vpr::synth
