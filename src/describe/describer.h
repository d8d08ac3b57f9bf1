// The per-image stage (SPEC section 2 steps 1-7): regions of the image (RegionSource: SAM masks, global, ...)
// -> SuperSegments of order o (eq. 1) -> aggregation (Aggregator: hard VLAD, ...) -> optional PCA + L2.
// One ImageDescriber per split is shared by the worker threads; its methods are const and thread-safe.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aggregate/aggregator.h"
#include "aggregate/pca.h"
#include "aggregate/vlad_pca.h"
#include "aggregate/vocabulary.h"
#include "io/caches.h"
#include "segments/adjacency.h"
#include "segments/grid.h"
#include "segments/iou_filter.h"
#include "segments/region_source.h"

namespace vpr {

// What the describer needs of a pipeline configuration (experiment/config.h builds it).
struct DescribeOptions {
  RegionOptions regions;
  AggregationOptions aggregation;
  PcaPrecision precision = PcaPrecision::kFloat64;  // PCA transform arithmetic
  // vlad-hard with PCA: FactorisedVladProjector (no C*D VLADs formed); false: HardVlad, then PcaProjector.
  bool factorised = true;
  // Paper 5.5 (database side): compute each image's IouTable (areas and pairwise intersections of its
  // SuperSegments, in pixels, or on the grid for sources without pixel masks). The filter itself runs per
  // cell after describing (IouFilterKept), so that every psi of a sweep shares the unfiltered descriptors.
  bool iou_tables = false;
  std::optional<int> local_count;  // regions.count = auto resolved (the dataset's mean segments per image)
  bool operator==(const DescribeOptions&) const = default;
};

struct ImageDescription {
  int num_segments = 0;
  int dim = 0;
  std::vector<float> descriptors;  // [S, dim]: what the index receives
  std::vector<double> raw;         // [S, raw_dim] before PCA (the aggregation's float64 output); empty on
                                   // the factorised path unless intermediates are kept
  std::optional<IouTable> iou;     // DescribeOptions::iou_tables: one row per descriptor
  // Factorised path: what Project needs instead of `raw` (the hard assignment, the kept SuperSegments).
  std::shared_ptr<const AssignedFeatures> assigned;
  RegionSet projection_regions;
  // Intermediates, kept when asked (tests, diagnostics).
  std::optional<Adjacency> adjacency;
  BoolMatrix order_adjacency;
  RegionSet base, regions;
  std::vector<int> labels;
};

// Given an image's number of SuperSegments S (its descriptors, after the rows an object query or nearest_grid
// keep), the rows wanted of them: indices in [0, S), in output order.
using RowChooser = std::function<std::vector<int>(int num_segments)>;

class ImageDescriber {
 public:
  // vocab may be null for aggregations without one; pca may be null (no projection: the float64 descriptors
  // are cast to float32, as the reference's faiss index receives them). feature_dim: D of the caches.
  ImageDescriber(const DescribeOptions& options, const GridMapping& grid, const Vocabulary* vocab,
                 const PcaModel* pca, int feature_dim);
  ~ImageDescriber();
  int out_dim() const;  // raw_dim(), or the PCA components
  int raw_dim() const { return aggregator_->dim(); }
  const GridMapping& grid() const { return *grid_; }
  const DescribeOptions& options() const { return options_; }
  bool reads_masks() const { return options_.regions.ReadsMasks(); }
  bool factorised() const { return factorised_ != nullptr; }  // projects with FactorisedVladProjector
  // Segments per image when they do not depend on the image (patches, local, global).
  std::optional<int> FixedCount() const { return source_->FixedCount(); }

  // Steps 1-6: fills `raw` (and the intermediates when asked), not `descriptors`. An image whose source
  // reads masks and that has none yields no segments.
  ImageDescription DescribeRaw(const RegionInput& in, const FeatureGrid& features, bool keep_intermediates) const;
  // DescribeRaw's `raw` rows picked by `choose` (the PCA training sample, SPEC 1.4), bit for bit, without
  // aggregating the other SuperSegments when the aggregation allows it (Aggregator::selectable_rows); no
  // intermediates, no IoU table, no projection (`num_segments` = the rows picked).
  ImageDescription DescribeRawRows(const RegionInput& in, const FeatureGrid& features, const RowChooser& choose) const;
  // Step 7 for several images at once: one PCA product over all their rows (GEMMs of a few hundred rows run
  // near the machine's sgemm rate, one image's ~90 rows do not). Fills `descriptors`, frees `raw` unless
  // keep_raw. Results do not depend on how images are grouped beyond the fixed group size the caller uses.
  void Project(const std::vector<ImageDescription*>& images, bool keep_raw = false) const;
  // Steps 1-7 for one image.
  ImageDescription Describe(const RegionInput& in, const FeatureGrid& features, bool keep_intermediates,
                            bool keep_raw = false) const;
  // SuperSegments only (no features needed).
  RegionSet Regions(const RegionInput& in, ImageDescription* keep = nullptr) const;

 private:
  ImageSegments SegmentsOf(const RegionInput& in, bool need_masks) const;
  // Rows of the SuperSegments that are the image's descriptors (nullopt = all).
  std::optional<std::vector<int>> KeptRows(const ImageSegments& seg, const SuperSegments& ss) const;
  SuperSegments Expand(const ImageSegments& seg, ImageDescription* keep) const;
  // SAM found nothing (and no object is appended): no segments.
  bool NoSegments(const RegionInput& in) const;
  // Expand, with the SuperSegments checked against the feature grid.
  SuperSegments ExpandOnGrid(const ImageSegments& seg, const FeatureGrid& features, ImageDescription* keep) const;
  DescribeOptions options_;
  const GridMapping* grid_;
  const PcaModel* pca_;
  const Vocabulary* vocab_;
  std::unique_ptr<RegionSource> source_;
  std::unique_ptr<Aggregator> aggregator_;
  std::unique_ptr<PcaProjector> projector_;
  std::unique_ptr<FactorisedVladProjector> factorised_;
};

// Masks-only input for image `masks.image` (index 0): the common case in tests and benchmarks.
inline RegionInput MasksInput(const ImageMasks& masks, int64_t index = 0) {
  RegionInput in;
  in.image = masks.image;
  in.index = index;
  in.masks = &masks;
  return in;
}

}  // namespace vpr
