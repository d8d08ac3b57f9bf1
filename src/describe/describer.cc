#include "describe/describer.h"

#include <algorithm>

#include "aggregate/vlad.h"
#include "segments/grid_nearest.h"
#include "segments/iou_filter.h"
#include "util/error.h"

namespace vpr {

ImageDescriber::ImageDescriber(const DescribeOptions& options, const GridMapping& grid, const Vocabulary* vocab,
                               const PcaModel* pca, int feature_dim)
    : options_(options), grid_(&grid), pca_(pca), vocab_(vocab) {
  source_ = MakeRegionSource(options_.regions, grid, options_.local_count);
  aggregator_ = MakeAggregator(options_.aggregation, vocab, feature_dim);
  if (pca_) {
    if (pca_->dim != raw_dim())
      ThrowInput("PCA model expects {}-dimensional descriptors, but the aggregation '{}' gives {}{}", pca_->dim,
                 EnumName(options_.aggregation.method), raw_dim(),
                 vocab && options_.aggregation.UsesVocabulary()
                     ? fmt::format(" (C*D = {}*{})", vocab->num_clusters, vocab->dim)
                     : std::string());
    // BLAS inside Apply runs on the calling worker thread only (the pipeline parallelises over images).
    if (options_.factorised && options_.aggregation.method == Aggregation::kVladHard && vocab)
      factorised_ = std::make_unique<FactorisedVladProjector>(*pca_, vocab->num_clusters, vocab->dim,
                                                              options_.precision);
    else
      projector_ = std::make_unique<PcaProjector>(*pca_, options_.precision, 1);
  }
}

ImageDescriber::~ImageDescriber() = default;

int ImageDescriber::out_dim() const { return pca_ ? static_cast<int>(pca_->n_components) : raw_dim(); }

SuperSegments ImageDescriber::Expand(const ImageSegments& seg, ImageDescription* keep) const {
  SuperSegments ss = ExpandSegments(seg, options_.regions.order);
  if (keep) {
    keep->adjacency = seg.adjacency;
    keep->order_adjacency = ss.order_adjacency;
    keep->base = seg.base;
  }
  return ss;
}

ImageSegments ImageDescriber::SegmentsOf(const RegionInput& in, bool need_masks) const {
  ImageSegments seg = source_->Segments(in, /*need_adjacency=*/options_.regions.order > 0, need_masks);
  // aggregation_options.nearest_grid: the masks map onto the grid by the nearest resize of the paper's SAP
  // (segments/grid_nearest.h) instead of SegVLAD's any-pixel rule; the adjacency is the masks' as before.
  if (options_.aggregation.nearest_grid && seg.pixel_masks())
    seg.base = MasksToGridNearest(*seg.pixel_masks(), grid_->grid_h(), grid_->grid_w());
  return seg;
}

std::optional<std::vector<int>> ImageDescriber::KeptRows(const ImageSegments& seg, const SuperSegments& ss) const {
  if (!seg.keep_rows.empty()) return seg.keep_rows;
  if (!options_.aggregation.nearest_grid) return std::nullopt;
  // The nearest rule misses thin masks: SuperSegments left without a patch (the reference's NaN rows) are left
  // out of the image's descriptors.
  std::vector<int> rows;
  for (int s = 0; s < ss.grid.rows(); ++s)
    if (ss.grid.RowCount(s) > 0) rows.push_back(s);
  if (rows.size() == static_cast<size_t>(ss.grid.rows())) return std::nullopt;
  return rows;
}

RegionSet ImageDescriber::Regions(const RegionInput& in, ImageDescription* keep) const {
  const ImageSegments seg = SegmentsOf(in, false);
  SuperSegments ss = Expand(seg, keep);
  const std::optional<std::vector<int>> rows = KeptRows(seg, ss);
  return rows ? SelectRows(ss.grid, *rows) : std::move(ss.grid);
}

namespace {

// Rows `rows` of a [S, dim] matrix.
std::vector<double> SelectMatrixRows(const std::vector<double>& x, int dim, const std::vector<int>& rows) {
  std::vector<double> out(rows.size() * static_cast<size_t>(dim));
  for (size_t i = 0; i < rows.size(); ++i)
    std::copy_n(x.data() + static_cast<size_t>(rows[i]) * dim, dim, out.data() + i * dim);
  return out;
}

}  // namespace

bool ImageDescriber::NoSegments(const RegionInput& in) const {
  return reads_masks() && in.masks && in.masks->count() == 0 && !in.object_mask;
}

SuperSegments ImageDescriber::ExpandOnGrid(const ImageSegments& seg, const FeatureGrid& features,
                                           ImageDescription* keep) const {
  SuperSegments ss = Expand(seg, keep);
  if (ss.grid.cols() != features.h * features.w)
    ThrowInput("image '{}': the feature grid is {}x{} but the masks map onto a {}x{} grid", features.image, features.h,
               features.w, grid_->grid_h(), grid_->grid_w());
  return ss;
}

ImageDescription ImageDescriber::DescribeRaw(const RegionInput& in, const FeatureGrid& features,
                                             bool keep_intermediates) const {
  ImageDescription out;
  out.dim = out_dim();
  if (NoSegments(in)) return out;  // a query with none counts as a miss
  const bool tables = options_.iou_tables;
  const bool need_masks = aggregator_->needs_masks() || (tables && source_->has_pixel_masks());
  const ImageSegments seg = SegmentsOf(in, need_masks);
  SuperSegments ss = ExpandOnGrid(seg, features, keep_intermediates ? &out : nullptr);
  AggregateInput ai;
  ai.features = &features;
  ai.regions = &ss.grid;
  ai.masks = seg.pixel_masks();
  ai.expansion = &ss.order_adjacency;
  if (factorised_) {
    // The projection comes from the assignment (Project); the VLADs are formed only as intermediates.
    auto a = std::make_shared<AssignedFeatures>(AssignFeatures(features, *vocab_));
    if (keep_intermediates) {
      out.raw = HardVlad(*a, ss.grid);
      out.labels = a->labels;
    }
    out.assigned = std::move(a);
  } else {
    out.raw = aggregator_->Aggregate(ai, keep_intermediates ? &out.labels : nullptr);
  }
  // Object queries: the virtual segment's SuperSegment only; nearest_grid: the SuperSegments with a patch.
  const std::optional<std::vector<int>> rows = KeptRows(seg, ss);
  if (tables) {
    // Paper 5.5: IoU of the SuperSegments' pixel masks (their "pixel area"), or of their grid masks when the
    // source has no pixel masks (local cells).
    RegionSet px = seg.pixel_masks() ? SuperSegmentPixelMasks(*seg.pixel_masks(), ss.order_adjacency) : ss.grid;
    if (rows) px = SelectRows(px, *rows);
    out.iou = MakeIouTable(px);
  }
  if (rows) {
    if (!out.raw.empty()) out.raw = SelectMatrixRows(out.raw, raw_dim(), *rows);
    ss.grid = SelectRows(ss.grid, *rows);
  }
  out.num_segments = ss.grid.rows();
  if (out.assigned) out.projection_regions = ss.grid;
  if (keep_intermediates) out.regions = std::move(ss.grid);
  return out;
}

ImageDescription ImageDescriber::DescribeRawRows(const RegionInput& in, const FeatureGrid& features,
                                                 const RowChooser& choose) const {
  ImageDescription out;
  out.dim = out_dim();
  if (NoSegments(in)) return out;
  const ImageSegments seg = SegmentsOf(in, aggregator_->needs_masks());
  const SuperSegments ss = ExpandOnGrid(seg, features, nullptr);
  // The picked descriptors as rows of the unfiltered SuperSegments.
  const std::optional<std::vector<int>> kept = KeptRows(seg, ss);
  const int S = kept ? static_cast<int>(kept->size()) : ss.grid.rows();
  std::vector<int> rows = choose(S);
  for (int& s : rows) {
    VPR_CHECK(s >= 0 && s < S, "image '{}': row {} picked of {} SuperSegments", features.image, s, S);
    if (kept) s = (*kept)[s];
  }
  out.num_segments = static_cast<int>(rows.size());
  if (rows.empty()) return out;
  AggregateInput ai;
  ai.features = &features;
  if (aggregator_->selectable_rows()) {
    const RegionSet picked = SelectRows(ss.grid, rows);
    ai.regions = &picked;
    out.raw = aggregator_->Aggregate(ai);
  } else {
    ai.regions = &ss.grid;
    ai.masks = seg.pixel_masks();
    ai.expansion = &ss.order_adjacency;
    out.raw = SelectMatrixRows(aggregator_->Aggregate(ai), raw_dim(), rows);
  }
  return out;
}

void ImageDescriber::Project(const std::vector<ImageDescription*>& images, bool keep_raw) const {
  const int V = raw_dim();
  int64_t rows = 0;
  for (const ImageDescription* d : images) rows += d->num_segments;
  for (ImageDescription* d : images) d->descriptors.resize(static_cast<size_t>(d->num_segments) * out_dim());
  if (factorised_) {
    std::vector<FactorisedVladInput> in;
    std::vector<float*> out;
    for (ImageDescription* d : images) {
      if (d->num_segments == 0) continue;
      VPR_CHECK(d->assigned != nullptr, "image with {} segments has no assignment for the factorised projection",
                d->num_segments);
      in.push_back({d->assigned.get(), &d->projection_regions});
      out.push_back(d->descriptors.data());
    }
    factorised_->Apply(in, out, /*l2_normalize=*/true);
    for (ImageDescription* d : images) {
      d->assigned.reset();
      d->projection_regions = RegionSet();
      if (!keep_raw) d->raw = std::vector<double>();
    }
    return;
  }
  if (rows > 0 && projector_) {
    // The float64 descriptors are gathered into one batch (each image's copy is freed as it is gathered); the
    // projector centres in float64 and, for the float32 transform, rounds x - mean once to float32.
    std::vector<double> x(static_cast<size_t>(rows) * V);
    int64_t r = 0;
    for (ImageDescription* d : images) {
      std::copy(d->raw.begin(), d->raw.end(), x.data() + r * V);
      r += d->num_segments;
      if (!keep_raw) d->raw = std::vector<double>();
    }
    std::vector<float> y(static_cast<size_t>(rows) * out_dim());
    projector_->Apply(x.data(), rows, y.data(), /*l2_normalize=*/true);
    r = 0;
    for (ImageDescription* d : images) {
      std::copy_n(y.data() + r * out_dim(), d->descriptors.size(), d->descriptors.data());
      r += d->num_segments;
    }
  } else if (!projector_) {
    // No PCA: the float64 descriptor cast to float32 is what the reference's faiss index receives.
    for (ImageDescription* d : images) {
      for (size_t i = 0; i < d->raw.size(); ++i) d->descriptors[i] = static_cast<float>(d->raw[i]);
      if (!keep_raw) d->raw = std::vector<double>();
    }
  }
}

ImageDescription ImageDescriber::Describe(const RegionInput& in, const FeatureGrid& features, bool keep_intermediates,
                                          bool keep_raw) const {
  ImageDescription out = DescribeRaw(in, features, keep_intermediates);
  Project({&out}, keep_raw || keep_intermediates);
  return out;
}

}  // namespace vpr
