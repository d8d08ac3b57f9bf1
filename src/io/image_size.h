// The pixel size of an image file from its header only (no decoding, no image library): JPEG (the SOFn
// marker), PNG (IHDR) and binary/ASCII PPM/PGM. Used where only the original size matters (revisitop query
// boxes are in original-image pixels, regions.query_crop).
#pragma once

#include "util/fs.h"

namespace vpr {

struct ImageSize {
  int width = 0, height = 0;
};

// InputError naming the file when it is missing, unreadable, of another format or has no size in its header.
ImageSize ReadImageSize(const fs::path& path);

}  // namespace vpr
