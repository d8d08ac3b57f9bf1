// Per-image SuperSegment descriptors (SPEC section 2 steps 1-7): masks -> centroids -> Delaunay adjacency ->
// order-o expansion -> grid masks -> SuperSegments -> hard VLAD -> (PCA + L2). One ImageDescriber is shared by
// the worker threads; Describe() is const and thread-safe.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "aggregate/pca.h"
#include "aggregate/vlad.h"
#include "aggregate/vocabulary.h"
#include "experiment/config.h"
#include "io/caches.h"
#include "segments/adjacency.h"
#include "segments/grid.h"

namespace vpr {

struct ImageDescription {
  int num_segments = 0;
  int dim = 0;
  std::vector<float> descriptors;  // [S, dim]: what the index receives
  // Intermediates, kept when asked (tests, diagnostics).
  std::vector<double> vlad;        // [S, C*D] before PCA
  Adjacency adjacency;
  BoolMatrix order_adjacency;
  RegionSet base, regions;
  std::vector<int> labels;
};

class ImageDescriber {
 public:
  // pca may be null (no projection: the float64 VLAD is cast to float32, as faiss receives it).
  ImageDescriber(const PipelineConfig& config, const GridMapping& grid, const Vocabulary& vocab,
                 const PcaModel* pca);
  // Output dimension (C*D, or the PCA components).
  int out_dim() const;
  int vlad_dim() const { return vocab_->num_clusters * vocab_->dim; }
  const GridMapping& grid() const { return *grid_; }
  // `context` names the image in error messages (split, file). keep_vlad keeps the pre-PCA descriptors.
  ImageDescription Describe(const ImageMasks& masks, const FeatureGrid& features, bool keep_intermediates,
                            bool keep_vlad = false) const;
  // Steps 1-6 only: fills `vlad` (and the intermediates when asked), not `descriptors`.
  ImageDescription DescribeVlad(const ImageMasks& masks, const FeatureGrid& features, bool keep_intermediates) const;
  // Step 7 for several images at once: one PCA product over all their rows (GEMMs of a few hundred rows run
  // near the machine's sgemm rate, one image's ~90 rows do not). Fills `descriptors`, frees `vlad` unless
  // keep_vlad. Results do not depend on how images are grouped beyond the fixed group size the caller uses.
  void Project(const std::vector<ImageDescription*>& images, bool keep_vlad = false) const;
  // SuperSegments only (no features needed).
  RegionSet Regions(const ImageMasks& masks, ImageDescription* keep = nullptr) const;

 private:
  PipelineConfig config_;
  const GridMapping* grid_;
  const Vocabulary* vocab_;
  const PcaModel* pca_;
  std::unique_ptr<PcaProjector> projector_;
};

}  // namespace vpr
