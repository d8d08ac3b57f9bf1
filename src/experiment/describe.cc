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

ImageDescription ImageDescriber::Describe(const ImageMasks& masks, const FeatureGrid& features,
                                          bool keep_intermediates, bool keep_vlad) const {
  ImageDescription out;
  out.dim = out_dim();
  if (config_.regions.source == "sam" && masks.count() == 0) return out;  // no segments
  RegionSet regions = Regions(masks, keep_intermediates ? &out : nullptr);
  if (regions.cols() != features.h * features.w)
    ThrowInput("image '{}': the feature grid is {}x{} but the masks map onto a {}x{} grid", features.image, features.h,
               features.w, grid_->grid_h(), grid_->grid_w());
  const AssignedFeatures a = AssignFeatures(features, *vocab_);
  const int S = regions.rows();
  std::vector<double> vlad = HardVlad(a, regions);
  out.num_segments = S;
  out.descriptors.resize(static_cast<size_t>(S) * out.dim);
  if (projector_) {
    projector_->Apply(vlad.data(), S, out.descriptors.data(), /*l2_normalize=*/true);
  } else {
    for (size_t i = 0; i < vlad.size(); ++i) out.descriptors[i] = static_cast<float>(vlad[i]);
  }
  if (keep_intermediates) {
    out.regions = std::move(regions);
    out.labels = a.labels;
  }
  if (keep_vlad || keep_intermediates) out.vlad = std::move(vlad);
  return out;
}

}  // namespace vpr
