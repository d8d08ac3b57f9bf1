// SAM masks -> feature grid by a plain nearest resize (torch interpolate mode="nearest" straight to h x w):
// patch (i, j) belongs to a mask iff the mask's pixel (floor(i * H_sam / h), floor(j * W_sam / w)) is on. This is
// the rule of the reference's aggFt(avg, segment=True, upsample=False) ("sap_grid" in the dev-sap fixture,
// README item 2), NOT the SegVLAD any-pixel rule of segments/grid.h: thin masks that no sample point hits become
// empty rows.
#pragma once

#include "io/caches.h"
#include "segments/regions.h"

namespace vpr {

RegionSet MasksToGridNearest(const ImageMasks& masks, int grid_h, int grid_w);

}  // namespace vpr
