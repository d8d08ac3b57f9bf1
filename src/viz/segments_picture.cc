#include "viz/segments_picture.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "util/error.h"
#include "util/strings.h"
#include "viz/draw.h"
#include "viz/retrieval.h"

namespace vpr::viz {

namespace {
const cv::Scalar kBaseColour{255, 255, 0}, kMemberColour{0, 150, 255}, kOutlineColour{0, 230, 255};

RegionOptions SamOrder(int order) {
  RegionOptions r;
  r.order = order;
  return r;
}

// Members of row s of the order-o SuperSegments: the base masks whose union it is.
std::vector<int> Members(const ImageMasks& masks, const GridMapping& grid, int order, int s) {
  const auto source = MakeRegionSource(SamOrder(order), grid);
  const ImageSegments seg = source->Segments(MasksInput(masks), order > 0, false);
  const SuperSegments ss = ExpandSegments(seg, order);
  std::vector<int> out;
  for (int u = 0; u < ss.order_adjacency.n; ++u)
    if (ss.order_adjacency.at(s, u)) out.push_back(u);
  return out;
}
}  // namespace

void ParseOrderRange(const std::string& text, SegmentsPictureOptions* o) {
  const size_t dots = text.find("..");
  try {
    o->first_order = std::stoi(text.substr(0, dots));
    o->last_order = dots == std::string::npos ? o->first_order : std::stoi(text.substr(dots + 2));
  } catch (const std::exception&) {
    ThrowConfig("show --order '{}': expected an order or a range such as 0..3", text);
  }
  if (o->first_order < 0 || o->last_order < o->first_order || o->last_order > 8)
    ThrowConfig("show --order '{}': orders must satisfy 0 <= first <= last <= 8", text);
}

int DefaultBaseSegment(const ImageMasks& masks, const GridMapping& grid) {
  const int S = static_cast<int>(masks.count());
  const double cx = masks.width / 2.0, cy = masks.height / 2.0, total = double(masks.width) * masks.height;
  std::vector<std::vector<int>> counts(4);  // [order][segment]: segments in the neighbourhood
  for (int order = 1; order <= 3; ++order)
    for (int s = 0; s < S; ++s) counts[order].push_back(static_cast<int>(Members(masks, grid, order, s).size()));
  int best = 0, best_steps = -1;
  double best_d = 1e300;
  for (int s = 0; s < S; ++s) {
    const cv::Mat base = MaskFromBits(masks.mask(s), masks.height, masks.width);
    if (cv::countNonZero(base) > total / 4 && S > 1) continue;
    int steps = 0;  // orders at which the SuperSegment grows
    for (int order = 1, prev = 1; order <= 3; prev = counts[order][s], ++order) steps += counts[order][s] > prev;
    const cv::Point c = MaskCentre(base, base.size());
    const double d = (c.x - cx) * (c.x - cx) + (c.y - cy) * (c.y - cy);
    if (steps > best_steps || (steps == best_steps && d < best_d)) best = s, best_steps = steps, best_d = d;
  }
  return best;
}

SegmentsPicture RenderSegmentsPicture(const cv::Mat& image, const ImageMasks& masks, const GridMapping& grid,
                                      const SegmentsPictureOptions& o) {
  if (masks.count() == 0) ThrowInput("show --segments: image '{}' has no masks", masks.image);
  SegmentsPicture pic;
  pic.segment = o.segment >= 0 ? o.segment : DefaultBaseSegment(masks, grid);
  if (pic.segment >= static_cast<int>(masks.count()))
    ThrowConfig("show --segment {}: image '{}' has {} masks (0..{})", pic.segment, masks.image, masks.count(),
                masks.count() - 1);
  const cv::Mat base = MaskFromBits(masks.mask(pic.segment), masks.height, masks.width);
  std::vector<cv::Mat> panels;
  for (int order = o.first_order; order <= o.last_order; ++order) {
    const std::vector<int> members = Members(masks, grid, order, pic.segment);
    cv::Mat others = cv::Mat::zeros(masks.height, masks.width, CV_8UC1);
    for (int u : members)
      if (u != pic.segment) others |= MaskFromBits(masks.mask(u), masks.height, masks.width);
    cv::Mat img = ScaleToHeight(image, o.tile_height);
    OverlayMask(img, others, kMemberColour, 0.45, 1);
    OverlayMask(img, base, kBaseColour, 0.65, 2);
    cv::Mat all = others | base, big;
    cv::resize(all, big, img.size(), 0, 0, cv::INTER_NEAREST);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(big, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(img, contours, -1, kOutlineColour, 3);
    cv::Mat title = Canvas({img.cols, 22});
    PutText(title, fmt::format("order {}: {} segment{}", order, members.size(), members.size() == 1 ? "" : "s"),
            {0, 0}, kTextColour, 0.5);
    panels.push_back(VConcat({title, img}, 2));
    pic.members.push_back(static_cast<int>(members.size()));
  }
  cv::Mat header = Canvas({900, 44});
  PutText(header, fmt::format("{}: base segment {} of {} and its SuperSegments (orders {}..{})", masks.image,
                              pic.segment, masks.count(), o.first_order, o.last_order), {0, 0}, kTextColour, 0.5);
  PutText(header, "cyan: base segment   orange: the other segments of its order-o neighbourhood   yellow: SuperSegment outline",
          {0, 22}, kTextColour, 0.42);
  cv::Mat body = VConcat({header, HConcat(panels, 10)}, 6);
  pic.image = Canvas({body.cols + 20, body.rows + 20});
  body.copyTo(pic.image(cv::Rect(10, 10, body.cols, body.rows)));
  return pic;
}

SegmentsPicture DatasetSegmentsPicture(const Dataset& ds, const std::string& backbone, const std::string& image,
                                       const SegmentsPictureOptions& o) {
  const CacheFiles& f = ds.Caches(backbone);
  bool query = false;
  const MaskCache db(f.db_masks);
  std::optional<MaskCache> q;
  if (!db.Has(image)) {
    q.emplace(f.q_masks);
    if (!q->Has(image))
      ThrowInput("show --segments: image '{}' is in neither masks cache of dataset '{}' ('{}', '{}')", image, ds.name,
                 f.db_masks.string(), f.q_masks.string());
    query = true;
  }
  const ImageMasks masks = query ? q->Read(image) : db.Read(image);
  const GridMapping grid(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  const LoadedImage img = LoadImageOrPlaceholder(ImagePath(ds, query, image), image, {ds.image_width, ds.image_height});
  return RenderSegmentsPicture(img.bgr, masks, grid, o);
}

}  // namespace vpr::viz
