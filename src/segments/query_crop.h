// regions.query_crop (revisitop queries cut to their gnd box, as far as whole-image caches allow): the SAM masks
// and DINO features of a query were computed on the whole image, so the crop can only restrict the masks.
// Each mask keeps its pixels whose centre, mapped to original-image coordinates, lies in the box
// [x1, x2] x [y1, y2] (revisitop's bbx, in pixels of the original image); masks left empty are dropped.
#pragma once

#include <array>

#include "io/caches.h"
#include "io/image_size.h"

namespace vpr {

// `box` = x1 y1 x2 y2 in pixels of the original image of size `original`; masks at their own (SAM) size. The
// scale is per axis (the caches resize without keeping the aspect ratio). InputError naming the image for a
// box that is not x1 <= x2, y1 <= y2.
ImageMasks CropMasksToBox(const ImageMasks& masks, const std::array<double, 4>& box, ImageSize original);

}  // namespace vpr
