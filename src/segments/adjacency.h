// Segment adjacency from the Delaunay triangulation of the mask centroids (paper section 3.2; SPEC section 2
// step 3), computed with Qhull using scipy.spatial.Delaunay's options ("d Qbb Qc Qz Q12 Qt") so that the
// triangulation, including which copy of a duplicated centroid is left out, is the one the reference saw.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "io/caches.h"
#include "segments/regions.h"
#include "util/enum.h"

namespace vpr {

// How images with fewer than 4 masks are handled (AdjacencyOptions::small_rule).
enum class SmallImageRule { kCode, kCorrected };
template <>
struct EnumNames<SmallImageRule> {
  static constexpr std::pair<SmallImageRule, std::string_view> kNames[] = {{SmallImageRule::kCode, "code"},
                                                                           {SmallImageRule::kCorrected, "corrected"}};
};

struct Point2 {
  double x = 0, y = 0;  // x = column, y = row (SAM pixel coordinates)
};

// Mean (column, row) of each mask's True pixels, as `np.nonzero(m).mean(1)[::-1]`. A mask with no pixel gets
// NaN coordinates (SAM never writes one; callers reject it).
std::vector<Point2> MaskCentroids(const ImageMasks& masks);
// The same for one height x width mask of 0/1 (or zero/nonzero) bytes.
Point2 MaskCentroid(const uint8_t* mask, int height, int width);

struct AdjacencyOptions {
  // How images with fewer than 4 masks are handled:
  //  "code"      (default): the released code's rule: every row gets A[v, {0, 1}] = 1 (A[v, {0}] with one mask)
  //              and no order expansion, so with exactly 3 masks row 2 lacks its own self-loop;
  //  "corrected": all masks of such an image are mutual neighbours (what Delaunay gives for <= 3 points) and the
  //              order expansion applies as usual.
  SmallImageRule small_rule = SmallImageRule::kCode;
};

struct Adjacency {
  BoolMatrix A;                   // order-1 adjacency incl. self-loops (after the small-image rule)
  bool delaunay_used = false;     // > 3 masks and Qhull triangulated them
  bool collinear_fallback = false;  // Qhull found the centroids flat: path graph along the line
  bool expand = true;             // false for the code's < 4-mask rule (order ignored)
  std::vector<int> coplanar;      // masks Qhull left out (duplicate centroids): only their self-loop
};

// Delaunay neighbours + self of each centroid. `context` (file / image) goes into error messages.
//
// Collinear centroids (> 3 masks, all on one line; the reference crashes with QhullError QH6154): the masks
// are ordered along the line by (x, y, index) and each is connected to its predecessor and successor
// (a path graph), which is what a triangulation of an infinitesimally perturbed line would share by every
// choice of perturbation. Identical centroids in that case are consecutive in the order and so connected.
Adjacency DelaunayAdjacency(const std::vector<Point2>& centroids, const AdjacencyOptions& options,
                            const std::string& context);

// The binarised order-o adjacency the aggregation uses: identity for o = 0; A itself (no expansion) for the
// code's small-image rule; binarise(A^o) otherwise.
BoolMatrix OrderAdjacency(const Adjacency& adj, int order);

}  // namespace vpr
