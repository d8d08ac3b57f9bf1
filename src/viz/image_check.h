// `vprbench datasets check NAME --images`: every listed image file exists under the dataset's image folder
// (db_dir / q_dir), decodes (OpenCV imgcodecs) and has the size the descriptor states (image_size).
#pragma once

#include <string>
#include <vector>

#include "datasets/check.h"
#include "datasets/dataset.h"

namespace vpr::viz {

// One issue per split and kind of problem (missing, undecodable, wrong size), naming up to max_listed files
// with the actual and expected sizes; an ok line per split when every image passes.
std::vector<CheckIssue> CheckImageFiles(const Dataset& ds, size_t max_listed = 5);

}  // namespace vpr::viz
