#include "viz/show.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <limits>

#include "io/caches.h"
#include "util/error.h"
#include "util/log.h"
#include "viz/draw.h"

namespace vpr::viz {

namespace {

constexpr int kGap = 10;
constexpr double kTitleScale = 0.42;
constexpr int kLineHeight = 18;

// Places images left to right (or rows top to bottom) on one canvas and remembers where each went.
struct Placed {
  cv::Mat image;
  cv::Point at;
};
cv::Mat Compose(const std::vector<Placed>& items) {
  int w = 1, h = 1;
  for (const auto& p : items) w = std::max(w, p.at.x + p.image.cols), h = std::max(h, p.at.y + p.image.rows);
  cv::Mat out = Canvas({w, h});
  for (const auto& p : items) p.image.copyTo(out(cv::Rect(p.at, p.image.size())));
  return out;
}

// Lines of text, at least `width` pixels wide (wider when a line needs it).
cv::Mat TextLines(const std::vector<std::pair<std::string, cv::Scalar>>& lines, int width, double scale = kTitleScale) {
  for (const auto& l : lines) width = std::max(width, TextSize(l.first, scale).width + 8);
  cv::Mat m = Canvas({std::max(1, width), std::max(1, static_cast<int>(lines.size()) * kLineHeight)});
  for (size_t i = 0; i < lines.size(); ++i) PutText(m, lines[i].first, {0, static_cast<int>(i) * kLineHeight}, lines[i].second, scale);
  return m;
}

std::vector<std::pair<std::string, cv::Scalar>> Plain(const std::vector<std::string>& lines) {
  std::vector<std::pair<std::string, cv::Scalar>> out;
  for (const auto& l : lines) out.emplace_back(l, kTextColour);
  return out;
}

// A tile with its title lines above; `image_at` receives the image's offset inside the result.
cv::Mat TileWithTitle(const Tile& t, int height, int title_lines, cv::Point* image_at) {
  const cv::Mat img = RenderTileImage(t, height);
  const cv::Mat lines = TextLines(Plain(t.title), img.cols);
  const cv::Mat title = lines(cv::Rect(0, 0, img.cols, lines.rows));  // as wide as the image
  const int th = title_lines * kLineHeight;
  *image_at = {0, th};
  return Compose({{title, {0, 0}}, {img, {0, th}}});
}

}  // namespace

cv::Mat RenderTileImage(const Tile& t, int height) {
  cv::Mat img = ScaleToHeight(t.image, height);
  for (const auto& o : t.overlays) OverlayMask(img, o.mask, o.colour, kOverlayAlpha, 2);
  for (const auto& o : t.overlays) {
    if (o.label.empty()) continue;
    const cv::Point c = MaskCentre(o.mask, img.size());
    const cv::Size s = TextSize(o.label, 0.45, 1);
    PutText(img, o.label, {std::clamp(c.x - s.width / 2, 0, std::max(0, img.cols - s.width - 6)),
                           std::clamp(c.y - s.height / 2, 0, std::max(0, img.rows - s.height - 6))},
            o.colour * 0.6, 0.45, 1);
  }
  if (t.query) DrawFrame(img, kQueryColour);
  else if (t.positive) DrawFrame(img, *t.positive ? kPositiveColour : kNegativeColour);
  return img;
}

cv::Mat Legend(int width, bool with_overlays) {
  struct Item {
    cv::Scalar swatch;
    bool filled;
    std::string text;
  };
  std::vector<Item> items = {{kQueryColour, false, "query"},
                             {kPositiveColour, false, "database image within the ground truth (positive)"},
                             {kNegativeColour, false, "database image that is not a positive"},
                             {kPlaceholderColour, true, "image file missing (placeholder)"}};
  if (with_overlays)
    items.push_back({PairColour(0), true, "matched SuperSegments: same colour in query and database image; "
                                          "number = cosine similarity"});
  cv::Mat m = Canvas({std::max(width, 200), static_cast<int>(items.size()) * 22 + 24});
  PutText(m, "Legend", {0, 0}, kTextColour, 0.45);
  for (size_t i = 0; i < items.size(); ++i) {
    const int y = 24 + static_cast<int>(i) * 22;
    const cv::Rect sw(4, y + 2, 28, 16);
    if (items[i].filled) {
      m(sw).setTo(items[i].swatch);
      cv::rectangle(m, sw, cv::Scalar(0, 0, 0), 1);
    } else {
      cv::rectangle(m, sw, items[i].swatch, 4);
    }
    PutText(m, items[i].text, {40, y}, kTextColour, 0.42);
  }
  return m;
}

Picture RenderQueryPicture(const QueryPictureSpec& spec) {
  Picture pic;
  std::vector<Placed> items;
  int y = 0;
  // Header.
  const cv::Mat header = TextLines(Plain(spec.title), 1200, 0.5);
  items.push_back({header, {0, 0}});
  y += header.rows + kGap;
  // Row 1: the query and its top-K.
  size_t title_lines = spec.query.title.size();
  for (const auto& t : spec.ranked) title_lines = std::max(title_lines, t.title.size());
  int x = 0, row_h = 0;
  auto place_tile = [&](const Tile& t, int lines, int px, int py) {
    cv::Point at;
    const cv::Mat m = TileWithTitle(t, spec.tile_height, lines, &at);
    items.push_back({m, {px, py}});
    row_h = std::max(row_h, m.rows);
    return cv::Rect(px + at.x, py + at.y, m.cols, m.rows - at.y);
  };
  pic.query = place_tile(spec.query, static_cast<int>(title_lines), x, y);
  x = pic.query.x + pic.query.width + 3 * kGap;
  for (const auto& t : spec.ranked) {
    pic.ranked.push_back(place_tile(t, static_cast<int>(title_lines), x, y));
    x = pic.ranked.back().x + pic.ranked.back().width + kGap;
  }
  int width = x;
  y += row_h + 2 * kGap;
  // Matched SuperSegment pairs.
  if (!spec.pairs.empty()) {
    const cv::Mat heading = TextLines({{"Matched SuperSegments of the top database images", kTextColour}}, 600, 0.5);
    items.push_back({heading, {0, y}});
    y += heading.rows + kGap / 2;
  }
  for (const auto& p : spec.pairs) {
    row_h = 0;
    const int lines = static_cast<int>(std::max(p.query.title.size(), p.db.title.size()));
    const cv::Rect q = place_tile(p.query, lines, 0, y);
    const cv::Rect d = place_tile(p.db, lines, q.x + q.width + kGap, y);
    const cv::Mat text = TextLines(p.lines, 200, 0.45);
    items.push_back({text, {d.x + d.width + kGap, d.y}});
    pic.pairs.emplace_back(q, d);
    width = std::max(width, d.x + d.width + kGap + text.cols);
    y += std::max(row_h, d.y - y + text.rows) + kGap;
  }
  y += kGap;
  if (!spec.notes.empty()) {
    const cv::Mat notes = TextLines(Plain(spec.notes), width, 0.42);
    items.push_back({notes, {0, y}});
    y += notes.rows + kGap;
  }
  items.push_back({Legend(std::min(width, 900), !spec.pairs.empty()), {0, y}});
  pic.image = Compose(items);
  // A margin around everything.
  cv::Mat framed = Canvas({pic.image.cols + 2 * kGap, pic.image.rows + 2 * kGap});
  pic.image.copyTo(framed(cv::Rect(kGap, kGap, pic.image.cols, pic.image.rows)));
  pic.image = framed;
  const cv::Point shift(kGap, kGap);
  pic.query += shift;
  for (auto& r : pic.ranked) r += shift;
  for (auto& [a, b] : pic.pairs) a += shift, b += shift;
  return pic;
}

// ---------------- which queries ----------------

std::vector<ChosenQuery> ChooseQueries(const nlohmann::ordered_json& result, const nlohmann::ordered_json* other,
                                       const ShowOptions& o) {
  const auto hits = result.at("first_hit").get<std::vector<int>>();
  const int64_t n = static_cast<int64_t>(hits.size());
  std::vector<ChosenQuery> out;
  int k = 0;
  for (int64_t q : o.queries) {
    if (q < 0 || q >= n) ThrowConfig("show --queries: query {} is out of range (the result has {} queries, 0..{})", q, n, n - 1);
    out.push_back({q, "query", ++k});
  }
  std::vector<int64_t> with_pos;
  for (int64_t q = 0; q < n; ++q)
    if (hits[q] != -2) with_pos.push_back(q);
  auto rank = [&](int64_t q) { return hits[q] < 0 ? std::numeric_limits<int>::max() : hits[q]; };
  std::vector<int64_t> by_rank = with_pos;
  std::stable_sort(by_rank.begin(), by_rank.end(), [&](int64_t a, int64_t b) { return rank(a) < rank(b); });
  for (int i = 0; i < o.best && i < static_cast<int>(by_rank.size()); ++i) out.push_back({by_rank[i], "best", i + 1});
  std::stable_sort(with_pos.begin(), with_pos.end(), [&](int64_t a, int64_t b) { return rank(a) > rank(b); });
  for (int i = 0; i < o.worst && i < static_cast<int>(with_pos.size()); ++i) out.push_back({with_pos[i], "worst", i + 1});
  if (other) {
    const auto other_hits = other->at("first_hit").get<std::vector<int>>();
    if (static_cast<int64_t>(other_hits.size()) != n)
      ThrowInput("show --disagree: the two results have {} and {} queries; they must be runs on the same dataset", n,
                 other_hits.size());
    k = 0;
    for (int64_t q = 0; q < n; ++q)
      if (hits[q] != -2 && (hits[q] == 0) != (other_hits[q] == 0)) out.push_back({q, "disagree", ++k});
  }
  return out;
}

// ---------------- pictures of a run ----------------

namespace {

std::string ShortName(const std::string& name, size_t max = 34) {
  return name.size() <= max ? name : "..." + name.substr(name.size() - (max - 3));
}

struct MaskSource {
  std::optional<MaskCache> db, q;
  explicit MaskSource(const RecomputedRun& run) {
    if (!OverlayUnavailableReason(run.config).empty()) return;
    const CacheFiles& f = run.dataset.Caches(run.config.backbone);
    db.emplace(f.db_masks);
    q.emplace(f.q_masks);
  }
  std::vector<cv::Mat> Of(const RecomputedRun& run, bool query, const std::string& name) const {
    const MaskCache& c = query ? *q : *db;
    const Dataset& ds = run.dataset;
    const GridMapping grid(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
    return SuperSegmentMasks(c.Read(name), run.config.DescribeFor(query).regions, grid);
  }
};

bool IsPositive(const Dataset& ds, int64_t q, int64_t d) {
  const auto& p = ds.gt.positives.at(static_cast<size_t>(q));
  return std::binary_search(p.begin(), p.end(), d);
}

// The query and one database image with their best matched SuperSegments tinted in pair colours.
PairRow MatchedPairRow(const RecomputedRun& run, int64_t q, int64_t d, const Tile& query, const Tile& db,
                       const std::vector<cv::Mat>& qmasks, const std::vector<cv::Mat>& dmasks, const ShowOptions& o) {
  PairRow row;
  row.query = query;
  row.query.title = {"query"};
  row.db = db;
  row.db.title = {db.title.at(0)};
  const std::vector<MatchedPair> pairs = MatchedPairs(run, q, d, static_cast<size_t>(o.pairs));
  for (size_t j = 0; j < pairs.size(); ++j) {
    const MatchedPair& p = pairs[j];
    if (p.query_segment >= static_cast<int>(qmasks.size()) || p.db_segment >= static_cast<int>(dmasks.size())) continue;
    const cv::Scalar c = PairColour(static_cast<int>(j));
    row.query.overlays.push_back({qmasks[p.query_segment], c, ""});
    row.db.overlays.push_back({dmasks[p.db_segment], c, fmt::format("{:.2f}", p.similarity)});
    row.lines.emplace_back(fmt::format("query segment {} <-> db segment {}: similarity {:.3f}", p.query_segment,
                                       p.db_segment, p.similarity), c * 0.7);
  }
  if (row.lines.empty()) row.lines.emplace_back("no query segment retrieved this image among its top matches", kTextColour);
  return row;
}

}  // namespace

Picture QueryPictureOf(const RecomputedRun& run, int64_t q, const ShowOptions& o) {
  const Dataset& ds = run.dataset;
  if (q < 0 || q >= static_cast<int64_t>(ds.q_images.size()))
    ThrowConfig("show: query {} is out of range ({} queries)", q, ds.q_images.size());
  const cv::Size fallback(ds.image_width, ds.image_height);
  const std::string& qname = ds.q_images[q];
  const std::vector<int64_t> ranked = run.result.contains("predictions")
                                          ? run.result["predictions"].at(q).get<std::vector<int64_t>>()
                                          : run.out.ranking.images.at(q);
  const int hit = run.result.contains("first_hit") ? run.result["first_hit"].at(q).get<int>() : -1;
  QueryPictureSpec spec;
  spec.tile_height = o.tile_height;
  spec.title = {fmt::format("{} - query {} of {}: {}", run.label, q, ds.q_images.size(), qname),
                hit == -2 ? std::string("this query has no positives in the database")
                : hit < 0 ? fmt::format("no positive among the {} ranked images", ranked.size())
                          : fmt::format("first positive at rank {}", hit + 1)};
  const LoadedImage qimg = LoadImageOrPlaceholder(ImagePath(ds, true, qname), qname, fallback);
  spec.query = {qimg.bgr, {"query", ShortName(qname)}, std::nullopt, true, {}};
  for (size_t i = 0; i < ranked.size() && static_cast<int>(i) < o.top_k; ++i) {
    const std::string& name = ds.db_images.at(ranked[i]);
    const bool pos = IsPositive(ds, q, ranked[i]);
    spec.ranked.push_back({LoadImageOrPlaceholder(ImagePath(ds, false, name), name, fallback).bgr,
                           {fmt::format("#{} db {} {}", i + 1, ranked[i], pos ? "positive" : "not positive"), ShortName(name)},
                           pos, false, {}});
  }
  const std::string why = OverlayUnavailableReason(run.config);
  if (!why.empty()) spec.notes.push_back(why);
  if (why.empty()) {
    const MaskSource masks(run);
    const std::vector<cv::Mat> qmasks = masks.Of(run, true, qname);
    for (size_t i = 0; i < spec.ranked.size() && static_cast<int>(i) < o.pair_images; ++i) {
      const std::vector<cv::Mat> dmasks = masks.Of(run, false, ds.db_images[ranked[i]]);
      PairRow row = MatchedPairRow(run, q, ranked[i], spec.query, spec.ranked[i], qmasks, dmasks, o);
      spec.pairs.push_back(std::move(row));
    }
    spec.notes.push_back(fmt::format("SuperSegments of order {}; pairs recomputed from the caches (best {} per image, "
                                     "each segment used once, among the {} matches per query segment that vote)",
                                     run.config.regions.order, o.pairs, run.config.ranking.segments_per_query));
  }
  return RenderQueryPicture(spec);
}

std::vector<fs::path> WriteShowPictures(const RecomputedRun& run, const RecomputedRun* other,
                                        const std::vector<ChosenQuery>& chosen, const ShowOptions& o,
                                        const fs::path& out_dir) {
  std::vector<fs::path> files;
  for (const auto& c : chosen) {
    cv::Mat img = QueryPictureOf(run, c.query, o).image;
    std::string stem = fmt::format("q{:04d}", c.query);
    if (c.kind != "query") stem += fmt::format("-{}-{}", c.kind, c.order);
    if (c.kind == "disagree" && other) img = VConcat({img, QueryPictureOf(*other, c.query, o).image}, 20);
    files.push_back(out_dir / (stem + ".png"));
    WritePng(files.back(), img);
    LogInfo("show: wrote {}", files.back().string());
  }
  return files;
}

std::vector<fs::path> WriteShowPictures(const fs::path& result_file, const ShowOptions& o, const RecomputeOptions& ro,
                                        const fs::path& out_dir) {
  const RecomputedRun run = Recompute(result_file, ro);
  std::optional<RecomputedRun> other;
  if (!o.disagree.empty()) other = Recompute(o.disagree, ro);
  std::vector<ChosenQuery> chosen = ChooseQueries(run.result, other ? &other->result : nullptr, o);
  if (chosen.empty()) {
    if (o.queries.empty() && o.best == 0 && o.worst == 0 && o.disagree.empty())
      ThrowConfig("show: choose queries with --queries, --best N, --worst N or --disagree OTHER_RESULT.json");
    LogWarn("show: no query matches the selection (e.g. the two results agree on every query)");
  }
  return WriteShowPictures(run, other ? &*other : nullptr, chosen, o, out_dir);
}

}  // namespace vpr::viz
