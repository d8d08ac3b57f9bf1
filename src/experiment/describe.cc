#include "experiment/describe.h"

#include "util/error.h"

namespace vpr {

ImageDescriber::ImageDescriber(const PipelineConfig& config, const GridMapping& grid, const Vocabulary& vocab,
                               const PcaModel* pca)
    : config_(config), grid_(&grid), vocab_(&vocab), pca_(pca) {
  if (pca_) {
    if (pca_->dim != vlad_dim())
      ThrowInput("PCA model expects {}-dimensional descriptors, but the vocabulary gives C*D = {}*{} = {}", pca_->dim,
                 vocab.num_clusters, vocab.dim, vlad_dim());
    // BLAS inside Apply runs on the calling worker thread only (the pipeline parallelises over images).
    projector_ = std::make_unique<PcaProjector>(
        *pca_, config.pca.precision == "float64" ? PcaPrecision::kFloat64 : PcaPrecision::kFloat32, 1);
  }
}

int ImageDescriber::out_dim() const { return pca_ ? static_cast<int>(pca_->n_components) : vlad_dim(); }

RegionSet ImageDescriber::Regions(const ImageMasks& masks, ImageDescription* keep) const {
  if (config_.regions.source == "global") {
    // AnyLoc: one region covering the whole grid (M = all ones, A = identity).
    RegionSet all(1, grid_->num_patches());
    for (int p = 0; p < grid_->num_patches(); ++p) all.Set(0, p);
    return all;
  }
  RegionSet base = grid_->MasksToGrid(masks);
  // SAM never writes an empty mask; one would give a zero VLAD (an arbitrary descriptor after PCA).
  for (int s = 0; s < base.rows(); ++s)
    if (base.RowCount(s) == 0)
      ThrowInput("mask {} (key '{}') of image '{}' is empty: it covers no pixel", s, masks.keys[s], masks.image);
  if (config_.regions.order == 0) {
    if (keep) keep->base = base;
    return base;
  }
  AdjacencyOptions aopt;
  aopt.small_rule = config_.regions.small_image_rule;
  Adjacency adj = DelaunayAdjacency(MaskCentroids(masks), aopt, "masks of image '" + masks.image + "'");
  BoolMatrix B = OrderAdjacency(adj, config_.regions.order);
  RegionSet regions = ExpandRegions(B, base);
  if (keep) {
    keep->adjacency = std::move(adj);
    keep->order_adjacency = std::move(B);
    keep->base = std::move(base);
  }
  return regions;
}

ImageDescription ImageDescriber::DescribeVlad(const ImageMasks& masks, const FeatureGrid& features,
                                              bool keep_intermediates) const {
  ImageDescription out;
  out.dim = out_dim();
  if (config_.regions.source == "sam" && masks.count() == 0) return out;  // no segments
  RegionSet regions = Regions(masks, keep_intermediates ? &out : nullptr);
  if (regions.cols() != features.h * features.w)
    ThrowInput("image '{}': the feature grid is {}x{} but the masks map onto a {}x{} grid", features.image, features.h,
               features.w, grid_->grid_h(), grid_->grid_w());
  const AssignedFeatures a = AssignFeatures(features, *vocab_);
  out.num_segments = regions.rows();
  out.vlad = HardVlad(a, regions);
  if (keep_intermediates) {
    out.regions = std::move(regions);
    out.labels = a.labels;
  }
  return out;
}

void ImageDescriber::Project(const std::vector<ImageDescription*>& images, bool keep_vlad) const {
  const int V = vlad_dim();
  int64_t rows = 0;
  for (const ImageDescription* d : images) rows += d->num_segments;
  for (ImageDescription* d : images) d->descriptors.resize(static_cast<size_t>(d->num_segments) * out_dim());
  if (rows > 0 && projector_) {
    // The float64 VLADs are gathered into one batch (each image's copy is freed as it is gathered); the
    // projector centres in float64 and, for the float32 transform, rounds x - mean once to float32.
    std::vector<double> x(static_cast<size_t>(rows) * V);
    int64_t r = 0;
    for (ImageDescription* d : images) {
      std::copy(d->vlad.begin(), d->vlad.end(), x.data() + r * V);
      r += d->num_segments;
      if (!keep_vlad) d->vlad = std::vector<double>();
    }
    std::vector<float> y(static_cast<size_t>(rows) * out_dim());
    projector_->Apply(x.data(), rows, y.data(), /*l2_normalize=*/true);
    r = 0;
    for (ImageDescription* d : images) {
      std::copy_n(y.data() + r * out_dim(), d->descriptors.size(), d->descriptors.data());
      r += d->num_segments;
    }
  } else if (!projector_) {
    // No PCA: the float64 VLAD cast to float32 is what the reference's faiss index receives.
    for (ImageDescription* d : images) {
      for (size_t i = 0; i < d->vlad.size(); ++i) d->descriptors[i] = static_cast<float>(d->vlad[i]);
      if (!keep_vlad) d->vlad = std::vector<double>();
    }
  }
}

ImageDescription ImageDescriber::Describe(const ImageMasks& masks, const FeatureGrid& features,
                                          bool keep_intermediates, bool keep_vlad) const {
  ImageDescription out = DescribeVlad(masks, features, keep_intermediates);
  Project({&out}, keep_vlad || keep_intermediates);
  return out;
}

}  // namespace vpr
