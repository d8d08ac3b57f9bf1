// SAM-like mask proposals for a synthetic view (at SAM resolution): the visible region of each visible object
// (small ones skipped, some dropped), "part" masks overlapping their object, merges of two touching objects,
// sky / ground (sometimes split in two), the visible part of each building; shuffled, never empty (SAM never
// writes area-0 masks, SPEC 1.1). Edge-case views get special mask sets (1, 2, 3 or 4 masks, a pair with
// identical centroids, collinear centroids).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "io/caches.h"
#include "synth/world.h"

namespace vpr::synth {

struct MaskSet {
  int height = 0, width = 0;
  std::vector<uint8_t> bits;            // [S, height, width] 0/1
  std::vector<std::string> provenance;  // per mask: "object:ID", "part:ID", "merge:ID+ID", "sky", "sky_left", ...
  std::vector<MaskMeta> meta;           // SAM record fields (area, bbox, ... derived from the mask)
  std::array<int, 2> dup_pair{-1, -1};  // kDupCentroid: the two masks with identical centroids
  int attempts = 1;                     // draws until the Delaunay screening passed
  bool degenerate = false;              // screening still failed after the last attempt
  size_t count() const { return provenance.size(); }
  const uint8_t* mask(size_t s) const { return bits.data() + s * static_cast<size_t>(height) * width; }
};

// labels: RenderLabels(world, view). Deterministic in (world seed, view split and serial).
MaskSet MakeMasks(const World& world, const View& view, const std::vector<int>& labels);

// Mask centroids as the pipeline computes them (SPEC 2 step 2): (mean column, mean row) of the on pixels.
std::vector<std::array<double, 2>> MaskCentroids(const uint8_t* bits, size_t count, int height, int width);

// True when a Delaunay triangulation of the points is not robust: all points collinear or identical, a
// near-collinear triple on the convex hull, or four near-co-circular points whose circle holds no other point
// (an ambiguous diagonal). "Near" is relative to the local size, `tol` 1e-6 of the point set's extent,
// so perturbations of ~1e-7 (float rounding between implementations) cannot change the triangulation.
// Exact duplicates are the caller's business (pass unique points). O(n^4): meant for n up to ~128.
bool DelaunayDegenerate(const std::vector<std::array<double, 2>>& points, double tol = 1e-6);

}  // namespace vpr::synth
