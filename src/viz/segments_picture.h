// `vprbench show --segments IMAGE --order 0..3`: one base segment and its SuperSegments of increasing order
// over the image, one panel per order, like the paper's figure of neighbourhood expansion (section 3.2): the
// base segment in cyan, the other segments of the order-o neighbourhood in orange, the SuperSegment's
// outline in yellow.
#pragma once

#include <opencv2/core.hpp>

#include <string>

#include "datasets/dataset.h"
#include "io/caches.h"
#include "segments/grid.h"
#include "segments/region_source.h"

namespace vpr::viz {

struct SegmentsPictureOptions {
  int first_order = 0, last_order = 3;
  int segment = -1;       // base segment (mask index in cache order); -1 = chosen (central, with neighbours)
  int tile_height = 240;
};

// "0..3", "2" or "1..2" -> first/last order; throws ConfigError naming the text.
void ParseOrderRange(const std::string& text, SegmentsPictureOptions* options);

// The base segment a picture uses by default: among segments covering at most a quarter of the image, the
// one whose SuperSegment grows at most of the orders 1..3, then the one nearest the image centre.
int DefaultBaseSegment(const ImageMasks& masks, const GridMapping& grid);

struct SegmentsPicture {
  cv::Mat image;
  int segment = 0;
  std::vector<int> members;  // segments in the neighbourhood per panel (count)
};
SegmentsPicture RenderSegmentsPicture(const cv::Mat& image, const ImageMasks& masks, const GridMapping& grid,
                                      const SegmentsPictureOptions& options);

// IMAGE looked up in the dataset's database masks cache, then its query masks cache (the backbone's caches);
// the image file from db_dir / q_dir (a placeholder when missing). Throws naming both caches when neither
// holds the image.
SegmentsPicture DatasetSegmentsPicture(const Dataset& ds, const std::string& backbone, const std::string& image,
                                       const SegmentsPictureOptions& options);

}  // namespace vpr::viz
