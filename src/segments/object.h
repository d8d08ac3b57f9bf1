// Object-of-interest queries (paper section 4.3, table 4): the annotated object (rasterised at the SAM
// resolution, datasets/ooi.h) is appended to the query image's SAM masks as one more, "virtual", segment; it
// then takes part in the centroids, the Delaunay adjacency and the order expansion like any mask, and only the
// SuperSegment of that row is used as the query. Table 4's settings: SegVLAD (order 3), SegVLAD order 0 (the
// object mask alone), Segment-to-Global (that descriptor against global database descriptors) and
// Global-to-Global (no object: the plain global pipeline).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/caches.h"

namespace vpr {

// Returns the masks with the object appended (key "ooi:" + object_id) and sets *virtual_index to its row.
// InputError naming the image and both sizes when the object mask is not masks.height x masks.width (an
// image without masks takes the object's size), or when the object covers no pixel.
ImageMasks AppendObjectSegment(const ImageMasks& masks, const std::vector<uint8_t>& object_mask, int object_w,
                               int object_h, const std::string& object_id, int* virtual_index);

}  // namespace vpr
