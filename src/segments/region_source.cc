#include "segments/region_source.h"

#include <algorithm>

#include "util/error.h"

namespace vpr {
namespace {

// Rows `rows` of r, in that order.
RegionSet SelectRows(const RegionSet& r, const std::vector<int>& rows) {
  RegionSet out(static_cast<int>(rows.size()), r.cols());
  for (size_t i = 0; i < rows.size(); ++i)
    std::copy_n(r.Row(rows[i]), r.words_per_row(), out.Row(static_cast<int>(i)));
  return out;
}

// S x (H*W) pixel masks of the SAM masks (plus an optional extra mask as the last row).
RegionSet PixelMasks(const ImageMasks& m, const std::vector<uint8_t>* extra) {
  const int S = static_cast<int>(m.count()) + (extra ? 1 : 0);
  const int n = m.height * m.width;
  RegionSet px(S, n);
  for (int s = 0; s < S; ++s) {
    const uint8_t* bits = s < static_cast<int>(m.count()) ? m.mask(s) : extra->data();
    for (int p = 0; p < n; ++p)
      if (bits[p]) px.Set(s, p);
  }
  return px;
}

// SAM segments (SPEC section 2 steps 1-5); with an object mask (object queries, table 4) the object is
// appended as a virtual segment: it takes part in the Delaunay adjacency like any mask, and only its
// SuperSegment is kept.
class SamSource : public RegionSource {
 public:
  SamSource(const RegionOptions& o, const GridMapping& grid) : o_(o), grid_(&grid) {}
  RegionSourceKind kind() const override { return o_.source; }

  ImageSegments Segments(const RegionInput& in, bool need_adjacency, bool need_pixels) const override {
    VPR_CHECK(in.masks, "the {} source needs the masks of image '{}'", EnumName(o_.source), in.image);
    const ImageMasks* masks = in.masks;
    ImageMasks with_object;
    if (in.object_mask) {
      if (in.object_mask->size() != static_cast<size_t>(grid_->sam_h()) * grid_->sam_w())
        ThrowInput("image '{}': the object mask has {} pixels, expected {}x{} (the SAM size)", in.image,
                   in.object_mask->size(), grid_->sam_w(), grid_->sam_h());
      with_object = *in.masks;
      if (with_object.count() == 0) {
        with_object.height = grid_->sam_h();
        with_object.width = grid_->sam_w();
      }
      with_object.keys.push_back("object");
      with_object.bits.insert(with_object.bits.end(), in.object_mask->begin(), in.object_mask->end());
      masks = &with_object;
    }
    ImageSegments out;
    out.base = grid_->MasksToGrid(*masks);
    // SAM never writes an empty mask; one would give a zero VLAD (an arbitrary descriptor after PCA).
    for (int s = 0; s < out.base.rows(); ++s)
      if (out.base.RowCount(s) == 0)
        ThrowInput("mask {} (key '{}') of image '{}' is empty: it covers no pixel", s, masks->keys[s], masks->image);
    if (need_adjacency) {
      AdjacencyOptions aopt;
      aopt.small_rule = o_.small_image_rule;
      out.adjacency = DelaunayAdjacency(MaskCentroids(*masks), aopt, "masks of image '" + masks->image + "'");
    }
    if (need_pixels) out.pixels = PixelMasks(*masks, nullptr);
    if (in.object_mask) out.keep_rows = {out.base.rows() - 1};
    return out;
  }

 private:
  RegionOptions o_;
  const GridMapping* grid_;
};

// AnyLoc: one region covering the whole grid (M = all ones, A = identity).
class GlobalSource : public RegionSource {
 public:
  explicit GlobalSource(const GridMapping& grid) : grid_(&grid) {}
  RegionSourceKind kind() const override { return RegionSourceKind::kGlobal; }
  ImageSegments Segments(const RegionInput&, bool, bool need_pixels) const override {
    ImageSegments out;
    out.base = RegionSet(1, grid_->num_patches());
    for (int p = 0; p < grid_->num_patches(); ++p) out.base.Set(0, p);
    if (need_pixels) {
      const int n = grid_->sam_h() * grid_->sam_w();
      out.pixels = RegionSet(1, n);
      for (int p = 0; p < n; ++p) out.pixels.Set(0, p);
    }
    return out;
  }

 private:
  const GridMapping* grid_;
};

}  // namespace

bool RegionSourceAvailable(RegionSourceKind kind) {
  switch (kind) {
    case RegionSourceKind::kSam:
    case RegionSourceKind::kGlobal:
    case RegionSourceKind::kObject:
      return true;
    default:
      return false;
  }
}

std::unique_ptr<RegionSource> MakeRegionSource(const RegionOptions& o, const GridMapping& grid) {
  switch (o.source) {
    case RegionSourceKind::kSam:
    case RegionSourceKind::kObject:
      return std::make_unique<SamSource>(o, grid);
    case RegionSourceKind::kGlobal:
      return std::make_unique<GlobalSource>(grid);
    default:
      ThrowConfig("regions.source: '{}' is not available in this build", EnumName(o.source));
  }
}

SuperSegments ExpandSegments(const ImageSegments& seg, int order) {
  SuperSegments out;
  const int S = seg.base.rows();
  if (order == 0 || !seg.adjacency) {
    out.grid = seg.base;
    out.pixels = seg.pixels;
    out.order_adjacency = BoolMatrix::Identity(S);
  } else {
    out.order_adjacency = OrderAdjacency(*seg.adjacency, order);
    out.grid = ExpandRegions(out.order_adjacency, seg.base);
    if (seg.pixels.rows() > 0) out.pixels = ExpandRegions(out.order_adjacency, seg.pixels);
  }
  if (!seg.keep_rows.empty()) {
    out.grid = SelectRows(out.grid, seg.keep_rows);
    if (out.pixels.rows() > 0) out.pixels = SelectRows(out.pixels, seg.keep_rows);
  }
  return out;
}

}  // namespace vpr
