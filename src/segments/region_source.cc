#include "segments/region_source.h"

#include <algorithm>

#include "segments/local.h"
#include "segments/object.h"
#include "util/error.h"

namespace vpr {

RegionSet SelectRows(const RegionSet& r, const std::vector<int>& rows) {
  RegionSet out(static_cast<int>(rows.size()), r.cols());
  for (size_t i = 0; i < rows.size(); ++i)
    std::copy_n(r.Row(rows[i]), r.words_per_row(), out.Row(static_cast<int>(i)));
  return out;
}

namespace {

// SAM segments (SPEC section 2 steps 1-5); with an object mask (object queries, table 4) the object is
// appended as a virtual segment (segments/object.h): it takes part in the Delaunay adjacency like any mask,
// and only its SuperSegment is kept.
class SamSource : public RegionSource {
 public:
  SamSource(const RegionOptions& o, const GridMapping& grid) : o_(o), grid_(&grid) {}
  RegionSourceKind kind() const override { return o_.source; }

  ImageSegments Segments(const RegionInput& in, bool need_adjacency, bool need_masks) const override {
    VPR_CHECK(in.masks, "the {} source needs the masks of image '{}'", EnumName(o_.source), in.image);
    ImageSegments out;
    out.input_masks = in.masks;
    int virtual_row = -1;
    if (in.object_mask) {
      out.own_masks = AppendObjectSegment(*in.masks, *in.object_mask, grid_->sam_w(), grid_->sam_h(), in.object_id,
                                          &virtual_row);
      out.keep_rows = {virtual_row};
    }
    const ImageMasks& masks = *out.pixel_masks();
    const std::vector<Point2> centroids = PoolMasks(masks, need_adjacency, out.base);
    // SAM never writes an empty mask; one would give a zero VLAD (an arbitrary descriptor after PCA).
    for (int s = 0; s < out.base.rows(); ++s)
      if (out.base.RowCount(s) == 0)
        ThrowInput("mask {} (key '{}') of image '{}' is empty: it covers no pixel", s, masks.keys[s], masks.image);
    if (need_adjacency) {
      AdjacencyOptions aopt;
      aopt.small_rule = o_.small_image_rule;
      out.adjacency = DelaunayAdjacency(centroids, aopt, "masks of image '" + masks.image + "'");
    }
    (void)need_masks;  // the masks are at hand anyway
    return out;
  }

 private:
  // grid_->MasksToGrid(masks) into `base`, and MaskCentroids(masks) when asked, in one pass over the masks:
  // each mask's centroid is taken while the mask is still in cache from its pooling (both passes are bound by
  // reading the masks from memory).
  std::vector<Point2> PoolMasks(const ImageMasks& masks, bool centroids, RegionSet& base) const {
    grid_->CheckMaskSize(masks);
    const int S = static_cast<int>(masks.count());
    base = RegionSet(S, grid_->num_patches());
    std::vector<Point2> out(centroids ? S : 0);
    for (int s = 0; s < S; ++s) {
      grid_->PoolInto(masks.mask(s), base, s);
      if (centroids) out[s] = MaskCentroid(masks.mask(s), masks.height, masks.width);
    }
    return out;
  }

  RegionOptions o_;
  const GridMapping* grid_;
};

// AnyLoc: one region covering the whole grid (M = all ones, A = identity).
class GlobalSource : public RegionSource {
 public:
  explicit GlobalSource(const GridMapping& grid) : grid_(&grid) {}
  RegionSourceKind kind() const override { return RegionSourceKind::kGlobal; }
  std::optional<int> FixedCount() const override { return 1; }
  ImageSegments Segments(const RegionInput& in, bool, bool need_masks) const override {
    ImageSegments out;
    out.base = RegionSet(1, grid_->num_patches());
    for (int p = 0; p < grid_->num_patches(); ++p) out.base.Set(0, p);
    if (need_masks) {
      ImageMasks m;
      m.image = in.image;
      m.height = grid_->sam_h();
      m.width = grid_->sam_w();
      m.keys = {"global"};
      m.bits.assign(static_cast<size_t>(m.height) * m.width, 1);
      out.own_masks = std::move(m);
    }
    return out;
  }

 private:
  const GridMapping* grid_;
};

// Square patches of regions.patch_size pixels at image resolution (table 7; segments/patches.h), with the
// 8-neighbourhood as adjacency for an optional order expansion.
class PatchSource : public RegionSource {
 public:
  PatchSource(const RegionOptions& o, const GridMapping& grid)
      : grid_(&grid), layout_(MakePatchLayout(grid.image_w(), grid.image_h(), o.patch_size)),
        base_(PatchRegions(layout_, grid.grid_h(), grid.grid_w())) {}
  RegionSourceKind kind() const override { return RegionSourceKind::kPatches; }
  std::optional<int> FixedCount() const override { return layout_.count(); }
  ImageSegments Segments(const RegionInput& in, bool need_adjacency, bool need_masks) const override {
    ImageSegments out;
    out.base = base_;
    if (need_adjacency) {
      Adjacency a;
      a.A = PatchAdjacency(layout_);
      out.adjacency = std::move(a);
    }
    if (need_masks) {
      out.own_masks = PatchPixelMasks(layout_, grid_->sam_w(), grid_->sam_h());
      out.own_masks->image = in.image;
    }
    return out;
  }

 private:
  const GridMapping* grid_;
  PatchLayout layout_;
  RegionSet base_;
};

// "Local features" (supplementary table 9): S grid cells drawn at random per image (segments/local.h); no
// adjacency, no pixel masks.
class LocalSource : public RegionSource {
 public:
  LocalSource(const RegionOptions& o, const GridMapping& grid, int count) : o_(o), grid_(&grid), count_(count) {}
  RegionSourceKind kind() const override { return RegionSourceKind::kLocal; }
  std::optional<int> FixedCount() const override { return std::min(count_, grid_->num_patches()); }
  bool has_pixel_masks() const override { return false; }
  ImageSegments Segments(const RegionInput& in, bool, bool) const override {
    ImageSegments out;
    out.base = LocalRegions(grid_->num_patches(), count_, o_.seed, in.split, in.index);
    return out;
  }

 private:
  RegionOptions o_;
  const GridMapping* grid_;
  int count_;
};

}  // namespace

// precomputed is not a region source: the pipeline reads its descriptors directly (experiment/pipeline.cc).
bool RegionSourceAvailable(RegionSourceKind) { return true; }

std::unique_ptr<RegionSource> MakeRegionSource(const RegionOptions& o, const GridMapping& grid,
                                               std::optional<int> count) {
  switch (o.source) {
    case RegionSourceKind::kSam:
    case RegionSourceKind::kObject:
      return std::make_unique<SamSource>(o, grid);
    case RegionSourceKind::kGlobal:
      return std::make_unique<GlobalSource>(grid);
    case RegionSourceKind::kPatches:
      return std::make_unique<PatchSource>(o, grid);
    case RegionSourceKind::kLocal: {
      const std::optional<int> n = o.count ? o.count : count;
      if (!n) ThrowConfig("regions.count: auto needs the dataset's mean segments per image (none was given)");
      return std::make_unique<LocalSource>(o, grid, *n);
    }
    default:
      ThrowConfig("regions.source: '{}' is not available in this build", EnumName(o.source));
  }
}

SuperSegments ExpandSegments(const ImageSegments& seg, int order) {
  SuperSegments out;
  const int S = seg.base.rows();
  if (order == 0 || !seg.adjacency) {
    out.grid = seg.base;
    out.order_adjacency = BoolMatrix::Identity(S);
  } else {
    out.order_adjacency = OrderAdjacency(*seg.adjacency, order);
    out.grid = ExpandRegions(out.order_adjacency, seg.base);
  }
  return out;
}

}  // namespace vpr
