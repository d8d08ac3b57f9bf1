// Object-of-interest annotations (SPEC 2.1, paper section 4.3 / table 4): the Baidu OOI annotations are not
// public, so vprbench defines the format (docs/adding-a-dataset.md, "Object-of-interest queries"):
//
//   format: vprbench-ooi/1          # JSON or YAML
//   coordinates: image              # resolution of boxes and polygons: image (the DINO input size of the
//                                   # descriptor), sam (the SAM size), or [W, H] (e.g. the original photos)
//   objects:
//     - id: shop-sign-01            # unique
//       image: IMG_0001.jpg         # the query image holding the object (a cache key)
//       box: [x1, y1, x2, y2]       # one of box, polygon ([[x, y], ...]) or mask (a .npy or .pgm/.pbm file,
//       positives: [a.jpg, 17]      # any resolution, non-zero = object); database names or indices
//       size: [W, H]                # optional per-object override of `coordinates`
//
// Shapes are rasterised at the SAM resolution: a SAM pixel (x, y) is on when its centre, mapped to the
// annotation resolution ((x + 0.5) * W / W_sam, (y + 0.5) * H / H_sam), lies in the box (x1 <= u < x2,
// y1 <= v < y2) or inside the polygon (even-odd rule). Mask files are resampled by nearest neighbour with the
// source index floor(i * H_src / H_sam), the rule of SPEC 2 step 5.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/py_values.h"
#include "util/fs.h"

namespace vpr {

struct OoiAnnotation {
  std::string id, image, shape;  // shape: box | polygon | mask
  std::array<double, 4> box{};
  std::vector<std::array<double, 2>> polygon;
  fs::path mask_file;
  int ann_width = 0, ann_height = 0;  // resolution of box / polygon coordinates
  std::vector<ImageRef> positives;
};

// Reads the annotation file; `image_w/h` and `sam_w/h` resolve `coordinates: image | sam`. Mask paths are
// relative to the annotation file's folder. Throws naming the file, the object and the field.
std::vector<OoiAnnotation> ReadOoiAnnotations(const fs::path& file, int image_w, int image_h, int sam_w, int sam_h);

std::vector<uint8_t> RasteriseBox(const std::array<double, 4>& box, int ann_w, int ann_h, int w, int h);
std::vector<uint8_t> RasterisePolygon(const std::vector<std::array<double, 2>>& poly, int ann_w, int ann_h, int w, int h);
// Nearest-neighbour resampling of a [src_h, src_w] 0/1 mask to [h, w].
std::vector<uint8_t> ResampleMask(const std::vector<uint8_t>& src, int src_w, int src_h, int w, int h);
// A mask file: .npy (2-D bool / integer / float array, non-zero = on) or netpbm .pgm / .pbm (P1, P2, P4, P5).
std::vector<uint8_t> ReadMaskFile(const fs::path& file, int* width, int* height);
// Writes a binary PGM (P5, 0 / 255), for fixtures.
void WritePgmMask(const fs::path& file, const std::vector<uint8_t>& mask, int width, int height);

}  // namespace vpr
