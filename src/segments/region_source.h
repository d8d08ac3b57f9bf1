// Where an image's regions come from (regions.source): the M and A of the factorised aggregation
// F = binarise(A^o M) T (paper eq. 2, supplementary 9.1). A RegionSource gives, for one image, the base
// regions M on the feature grid (S x N), the adjacency A that SuperSegments expand over, and, when an
// aggregation or the IoU filter asks for them, the same regions at the SAM pixel resolution. Sources are
// chosen by name through MakeRegionSource (like faiss's index_factory); adding one is one class here.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/caches.h"
#include "segments/adjacency.h"
#include "segments/grid.h"
#include "segments/patches.h"
#include "segments/regions.h"
#include "util/enum.h"

namespace vpr {

enum class RegionSourceKind {
  kSam,          // SAM segments from the masks cache (SegVLAD, the default)
  kPatches,      // square patches of patch_size pixels at image resolution (table 7)
  kGlobal,       // one region = the whole grid (AnyLoc)
  kLocal,        // S grid cells drawn at random (supplementary table 9)
  kObject,       // SAM segments; queries: the annotated object appended as a virtual segment (table 4)
  kPrecomputed,  // global descriptors of another method from an HDF5 file (SPEC 1.5): no regions at all
};
template <>
struct EnumNames<RegionSourceKind> {
  static constexpr std::pair<RegionSourceKind, std::string_view> kNames[] = {
      {RegionSourceKind::kSam, "sam"},       {RegionSourceKind::kPatches, "patches"},
      {RegionSourceKind::kGlobal, "global"}, {RegionSourceKind::kLocal, "local"},
      {RegionSourceKind::kObject, "object"}, {RegionSourceKind::kPrecomputed, "precomputed"}};
};

// Table 4: what the database side of an object query is.
enum class ObjectQuery {
  kSegvlad,          // database: SAM SuperSegments (SegVLAD, or SegVLAD order 0)
  kSegmentToGlobal,  // database: one global descriptor per image; query: the object's SuperSegment
};
template <>
struct EnumNames<ObjectQuery> {
  static constexpr std::pair<ObjectQuery, std::string_view> kNames[] = {
      {ObjectQuery::kSegvlad, "segvlad"}, {ObjectQuery::kSegmentToGlobal, "segment-to-global"}};
};

struct RegionOptions {
  RegionSourceKind source = RegionSourceKind::kSam;
  int order = 3;  // SuperSegment order o (paper eq. 1); the pipeline's default is 0 for global/local/patches/precomputed
  SmallImageRule small_image_rule = SmallImageRule::kCode;
  int patch_size = 32;           // patches: side in pixels at image resolution (16/32/64/128: table 7)
  std::optional<int> count;      // local: cells per image; nullopt = auto (the dataset's mean SAM segments per image)
  uint64_t seed = 42;            // local: sampling seed (per image: DeriveSeed(seed, image index))
  ObjectQuery object_query = ObjectQuery::kSegvlad;
  std::string descriptors;       // precomputed: the HDF5 file of global descriptors
  // sam: revisitop queries cut to their gnd box (segments/query_crop.h; applied by the pipeline to the query
  // masks before the source sees them).
  bool query_crop = false;
  bool operator==(const RegionOptions&) const = default;
  // Whether the source reads each image's SAM masks (local with count auto only counts them, once).
  bool ReadsMasks() const { return source == RegionSourceKind::kSam || source == RegionSourceKind::kObject; }
};

// One image as a region source sees it.
struct RegionInput {
  std::string image;               // for error messages
  std::string split;               // "database" / "query" (seeded per-image choices)
  int64_t index = 0;               // position in its split (seeded per-image choices)
  const ImageMasks* masks = nullptr;  // SAM masks (sources that read them)
  // Object queries: the annotated object at the SAM resolution ([sam_h, sam_w] 0/1), appended as the last
  // segment; null for database images and other sources.
  const std::vector<uint8_t>* object_mask = nullptr;
  std::string object_id;
};

// The regions of one image before the order expansion.
struct ImageSegments {
  RegionSet base;                      // M: S x N segments on the feature grid
  std::optional<Adjacency> adjacency;  // A: what SuperSegments expand over; nullopt = none (order ignored)
  // The base segments as pixel masks at the SAM resolution (sap-mask, the IoU filter), when asked for and
  // the source has them: the input masks themselves, or masks the source made (patches, object queries).
  const ImageMasks* pixel_masks() const { return own_masks ? &*own_masks : input_masks; }
  std::optional<ImageMasks> own_masks;
  const ImageMasks* input_masks = nullptr;
  // Rows that are the image's descriptors (object queries: only the virtual segment's SuperSegment);
  // empty = all rows.
  std::vector<int> keep_rows;
};

class RegionSource {
 public:
  virtual ~RegionSource() = default;
  virtual RegionSourceKind kind() const = 0;
  // need_adjacency: the order is > 0; need_masks: the aggregation or the IoU filter needs pixel masks.
  virtual ImageSegments Segments(const RegionInput& in, bool need_adjacency, bool need_masks) const = 0;
  // Segments per image when it does not depend on the image (patches, local, global); nullopt = read the masks.
  virtual std::optional<int> FixedCount() const { return std::nullopt; }
  // Whether Segments can give pixel masks.
  virtual bool has_pixel_masks() const { return true; }
};

// The source named by options.source, on `grid`. `count` resolves regions.count = auto for local (the
// caller computes the dataset's mean segments per image). Throws ConfigError for a source this build lacks.
std::unique_ptr<RegionSource> MakeRegionSource(const RegionOptions& options, const GridMapping& grid,
                                               std::optional<int> count = std::nullopt);
// Whether MakeRegionSource implements `kind` (Check() refuses the others before any work).
bool RegionSourceAvailable(RegionSourceKind kind);

// SuperSegments S = binarise(binarise(A^o) M) of eq. 1 (all rows; keep_rows is applied after aggregation).
struct SuperSegments {
  RegionSet grid;
  BoolMatrix order_adjacency;  // binarise(A^o): the expansion (identity without adjacency or for o = 0)
};
SuperSegments ExpandSegments(const ImageSegments& segments, int order);

// Rows `rows` of r, in that order.
RegionSet SelectRows(const RegionSet& r, const std::vector<int>& rows);

}  // namespace vpr
