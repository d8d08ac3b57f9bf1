// `vprbench show RESULT.json --out DIR`: one picture per chosen query (docs/pictures.md). The query and its
// top-K database images side by side, each database image framed green (a positive) or red (not); then, for
// the top database images, the query and that image again with their best-matching SuperSegment pairs drawn
// as semi-transparent coloured masks with contours (the same colour in both, the cosine similarity written
// beside the database segment), and a legend. Missing image files become grey placeholders with the name.
#pragma once

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "viz/retrieval.h"

namespace vpr::viz {

// ---------------- layout (pure drawing: tested pixel by pixel) ----------------

struct Overlay {
  cv::Mat mask;        // 0/255 at any resolution (resized to the tile)
  cv::Scalar colour;
  std::string label;   // written at the mask's centre (e.g. the similarity); empty = none
};

struct Tile {
  cv::Mat image;                     // BGR, any size (scaled to the picture's tile height)
  std::vector<std::string> title;    // lines above the image
  std::optional<bool> positive;      // green / red frame; nullopt = no frame
  bool query = false;                // the query's frame colour
  std::vector<Overlay> overlays;
};

struct PairRow {
  Tile query, db;
  std::vector<std::pair<std::string, cv::Scalar>> lines;  // text beside the pair (one line per matched pair)
};

struct QueryPictureSpec {
  std::vector<std::string> title;  // header lines
  Tile query;
  std::vector<Tile> ranked;        // top-K database images, best first
  std::vector<PairRow> pairs;      // matched SuperSegments of the top database images
  std::vector<std::string> notes;  // printed above the legend (e.g. why there are no overlays)
  int tile_height = 200;
};

struct Picture {
  cv::Mat image;
  cv::Rect query;                   // where each tile's image landed (frames included)
  std::vector<cv::Rect> ranked;
  std::vector<std::pair<cv::Rect, cv::Rect>> pairs;
};

Picture RenderQueryPicture(const QueryPictureSpec& spec);
// The tile's image scaled to `height`, overlays blended, frame drawn (no title).
cv::Mat RenderTileImage(const Tile& tile, int height);
// What frames and colours mean, `width` pixels wide.
cv::Mat Legend(int width, bool with_overlays);

// ---------------- which queries ----------------

struct ShowOptions {
  std::vector<int64_t> queries;  // 0-based query indices (--queries 3,17)
  int best = 0, worst = 0;       // --best N / --worst N (by the rank of the first positive)
  fs::path disagree;             // --disagree OTHER_RESULT.json
  int top_k = 5;                 // database images shown per query
  int pair_images = 2;           // top database images whose matched SuperSegments are drawn
  int pairs = 3;                 // matched pairs drawn per database image
  int tile_height = 200;
};

struct ChosenQuery {
  int64_t query = 0;
  std::string kind;  // "query", "best", "worst", "disagree"
  int order = 0;     // 1-based position within its kind
};

// From the results' first_hit (0-based rank of the first positive; -1 none in the ranking; -2 no positives):
// best = smallest ranks first, worst = misses first then the largest ranks (queries without positives are
// never chosen), disagree = queries one result has right at R@1 and the other not. Ties: lower index first.
std::vector<ChosenQuery> ChooseQueries(const nlohmann::ordered_json& result, const nlohmann::ordered_json* other,
                                       const ShowOptions& options);

// The picture of query q of a recomputed run (recorded ranking, recomputed matches).
Picture QueryPictureOf(const RecomputedRun& run, int64_t q, const ShowOptions& options);

// Writes DIR/qNNNN[-KIND-N].png for every chosen query (disagreements: both results' pictures, one above the
// other) and returns the files.
std::vector<fs::path> WriteShowPictures(const fs::path& result_file, const ShowOptions& options,
                                        const RecomputeOptions& recompute, const fs::path& out_dir);
// The same from runs already recomputed (other may be null unless there are disagreements).
std::vector<fs::path> WriteShowPictures(const RecomputedRun& run, const RecomputedRun* other,
                                        const std::vector<ChosenQuery>& chosen, const ShowOptions& options,
                                        const fs::path& out_dir);

}  // namespace vpr::viz
