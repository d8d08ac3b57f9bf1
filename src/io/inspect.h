// `vprbench inspect`: validate a cache or model file and summarise it (images, masks per image, mask and grid
// sizes, D, dtype, whether features are L2-normalised, tensor shapes). Structural checks cover every image;
// value checks (finite, norms) read `sample_images` images (all of them with full = true).
#pragma once

#include <string>

#include "util/fs.h"

namespace vpr {

struct InspectOptions {
  bool full = false;       // read every image's values, not only a sample
  int sample_images = 5;
};

// Returns the human-readable summary; throws InputError naming the file and the problem when invalid.
std::string InspectFile(const fs::path& path, const InspectOptions& options = {});

}  // namespace vpr
