// IoU filtering of database SuperSegments (paper section 5.5, supplementary table 8): sort an image's regions
// by pixel area, descending (stable: equal areas keep their index order), and keep a region unless its IoU
// with an already kept region exceeds psi. psi = 1 keeps everything (an IoU never exceeds 1; identical regions
// are both kept); psi = 0 keeps only regions disjoint from every kept one. Database side only (the caller's
// business). Regions are rows of a RegionSet of any resolution: pixel masks (SuperSegmentPixelMasks, the
// paper's "pixel area") or grid masks.
#pragma once

#include <vector>

#include "io/caches.h"
#include "segments/regions.h"

namespace vpr {

// What the filter needs of one image's regions: their areas and the sizes of their pairwise intersections.
// Stored beside the database descriptors (unfiltered), so that every psi of a sweep filters the same
// descriptors (experiment/iou_tables.h). Only pairs with a non-empty intersection are listed (a < b, ordered
// by a then b).
struct IouPair {
  int32_t a = 0, b = 0;
  int64_t inter = 0;
  bool operator==(const IouPair&) const = default;
};
struct IouTable {
  std::vector<int64_t> area;
  std::vector<IouPair> pairs;
  int size() const { return static_cast<int>(area.size()); }
  bool operator==(const IouTable&) const = default;
};

// The table of the rows of `masks` (pairs whose first/last non-zero words do not overlap are skipped).
IouTable MakeIouTable(const RegionSet& masks);

// Kept region indices in ascending index order (so kept descriptors keep their relative order).
// ConfigError naming iou_filter.psi outside [0, 1].
std::vector<int> IouFilterKept(const IouTable& table, double psi);
// The same on the masks themselves: IouFilterKept(MakeIouTable(masks), psi).
std::vector<int> IouFilterKept(const RegionSet& masks, double psi);

// The SuperSegments of `expansion` (S x S, row s = base masks OR-ed into s) as pixel masks at the SAM
// resolution: row s has masks.height * masks.width columns.
RegionSet SuperSegmentPixelMasks(const ImageMasks& masks, const BoolMatrix& expansion);

// Intersection and union sizes of two rows (popcounts), exposed for tests.
int64_t IntersectionCount(const RegionSet& a, int ra, const RegionSet& b, int rb);

}  // namespace vpr
