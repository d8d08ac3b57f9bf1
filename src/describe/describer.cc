#include "describe/describer.h"

#include <algorithm>

#include "util/error.h"

namespace vpr {

ImageDescriber::ImageDescriber(const DescribeOptions& options, const GridMapping& grid, const Vocabulary* vocab,
                               const PcaModel* pca, int feature_dim)
    : options_(options), grid_(&grid), pca_(pca) {
  source_ = MakeRegionSource(options_.regions, grid);
  aggregator_ = MakeAggregator(options_.aggregation, vocab, feature_dim);
  if (pca_) {
    if (pca_->dim != raw_dim())
      ThrowInput("PCA model expects {}-dimensional descriptors, but the aggregation '{}' gives {}{}", pca_->dim,
                 EnumName(options_.aggregation.method), raw_dim(),
                 vocab && options_.aggregation.UsesVocabulary()
                     ? fmt::format(" (C*D = {}*{})", vocab->num_clusters, vocab->dim)
                     : std::string());
    // BLAS inside Apply runs on the calling worker thread only (the pipeline parallelises over images).
    projector_ = std::make_unique<PcaProjector>(*pca_, options_.precision, 1);
  }
}

ImageDescriber::~ImageDescriber() = default;

int ImageDescriber::out_dim() const { return pca_ ? static_cast<int>(pca_->n_components) : raw_dim(); }

SuperSegments ImageDescriber::Expand(const RegionInput& in, ImageDescription* keep) const {
  const int order = options_.regions.order;
  const bool pixels = options_.need_pixels || aggregator_->needs_pixels();
  ImageSegments seg = source_->Segments(in, /*need_adjacency=*/order > 0, pixels);
  SuperSegments ss = ExpandSegments(seg, order);
  if (keep) {
    keep->adjacency = std::move(seg.adjacency);
    keep->order_adjacency = ss.order_adjacency;
    keep->base = std::move(seg.base);
  }
  return ss;
}

RegionSet ImageDescriber::Regions(const RegionInput& in, ImageDescription* keep) const {
  return Expand(in, keep).grid;
}

ImageDescription ImageDescriber::DescribeRaw(const RegionInput& in, const FeatureGrid& features,
                                             bool keep_intermediates) const {
  ImageDescription out;
  out.dim = out_dim();
  // SAM found nothing (and no object is appended): no segments; a query with none counts as a miss.
  if (reads_masks() && in.masks && in.masks->count() == 0 && !in.object_mask) return out;
  SuperSegments ss = Expand(in, keep_intermediates ? &out : nullptr);
  if (ss.grid.cols() != features.h * features.w)
    ThrowInput("image '{}': the feature grid is {}x{} but the masks map onto a {}x{} grid", features.image, features.h,
               features.w, grid_->grid_h(), grid_->grid_w());
  AggregateInput ai;
  ai.features = &features;
  ai.regions = &ss.grid;
  ai.pixels = ss.pixels.rows() > 0 ? &ss.pixels : nullptr;
  ai.grid = grid_;
  out.num_segments = ss.grid.rows();
  out.raw = aggregator_->Aggregate(ai, keep_intermediates ? &out.labels : nullptr);
  if (options_.need_pixels) out.pixels = std::move(ss.pixels);
  if (keep_intermediates) out.regions = std::move(ss.grid);
  return out;
}

void ImageDescriber::Project(const std::vector<ImageDescription*>& images, bool keep_raw) const {
  const int V = raw_dim();
  int64_t rows = 0;
  for (const ImageDescription* d : images) rows += d->num_segments;
  for (ImageDescription* d : images) d->descriptors.resize(static_cast<size_t>(d->num_segments) * out_dim());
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
