// The PCA projection of SuperSegment hard VLADs computed without forming the VLADs (issue 8 item 3).
//
// The VLAD of region s is x_s = (1 / Z_s) sum_k a_sk V_sk with V_sk = sum_{p in s, label(p) = k} r_p (the
// residuals of cluster k's patches in s), a_sk = 1 / max(|V_sk|, eps) (intra-normalisation) and Z_s the norm
// of the intra-normalised row (paper eq. 2-3, aggregate/vlad.h). Its projection is linear per cluster block:
//   x_s W^T = (1 / Z_s) sum_k a_sk sum_{p in s, label k} P_p,   P_p = r_p W_k^T  (W_k: cluster k's D columns),
// so one product per patch (N x D x d) replaces one per region and cluster (S x C*D x d), and the block norms
// come from small Gram products: |V_sk|^2 = b_sk^T (R_k R_k^T) b_sk (b_sk: the indicator of s among cluster
// k's patches). Patches in the same regions with the same label ("atoms") always appear together, so their
// residuals are summed first (in float64) and R_k, P and b run over atoms: A x D x d with A a few hundred. Then y_s = (x_s W^T - mean_ W^T) / sqrt(explained_variance_) and the row L2 normalisation,
// exactly PcaProjector::Apply(HardVlad(...)) up to rounding.
//
// kFloat64 runs every product in float64 (parity with the reference's float64 VLAD + PCA); kFloat32 runs
// them in float32 (sgemm), with the final centring, whitening and norm in float64. Several images are
// projected together so that each cluster's product has a few hundred rows; the result of an image depends
// only on the group it is projected with (callers use fixed groups), never on the thread count: Apply runs
// single-threaded BLAS on the calling thread.
#pragma once

#include <cstdint>
#include <vector>

#include "aggregate/pca.h"
#include "aggregate/vocabulary.h"
#include "segments/regions.h"

namespace vpr {

// One image of a projection group: its hard assignment and its regions on the feature grid (S x N).
struct FactorisedVladInput {
  const AssignedFeatures* assigned = nullptr;
  const RegionSet* regions = nullptr;
};

class FactorisedVladProjector {
 public:
  // model.dim must be num_clusters * dim (the hard VLAD's C*D); the model must outlive the projector. For
  // kFloat64 a float64 copy of the components is kept (n_components * C*D * 8 bytes).
  FactorisedVladProjector(const PcaModel& model, int num_clusters, int dim, PcaPrecision precision);
  int64_t out_dim() const { return model_->n_components; }
  PcaPrecision precision() const { return precision_; }
  // out[i]: [images[i].regions->rows(), out_dim()] row-major; rows L2-normalised when l2_normalize (a row
  // whose projection is exactly zero stays zero, as in PcaProjector).
  void Apply(const std::vector<FactorisedVladInput>& images, const std::vector<float*>& out,
             bool l2_normalize = true) const;
  // Atoms of one image (patches in no region are not counted), and the floating-point operations of Apply
  // for one image with that many atoms (the products only), for benchmarks.
  static int64_t CountAtoms(const AssignedFeatures& assigned, const RegionSet& regions);
  static double Flops(int64_t atoms, int64_t regions, int dim, int num_clusters, int64_t components);

 private:
  template <typename T>
  void ApplyImpl(const T* components, const std::vector<FactorisedVladInput>& images, const std::vector<float*>& out,
                 bool l2_normalize) const;
  const PcaModel* model_;
  int num_clusters_, dim_;
  PcaPrecision precision_;
  std::vector<double> components64_;  // kFloat64 only: [n_components, C*D]
  std::vector<double> mean_proj_;     // mean_ @ components_^T in float64
  std::vector<double> scale_;         // (double)sqrtf(explained_variance_) or 1, as PcaProjector
};

}  // namespace vpr
