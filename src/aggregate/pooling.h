// Pooling aggregations over regions on the feature grid, in the factorised form F = M T of the paper
// (eq. 2 with binarise(A^o M) = `regions`; supplementary 9.1 "SAP", "GAP", "GeM"):
//   sap : F[s] = (M T)[s] / |s| with T = the L2-normalised patch features (segment average pooling on the grid);
//   gap : sap with one all-ones region (global average pooling);
//   gem : F[s] = ((M T^p)[s] / |s|)^(1/p) per dimension (generalised mean, Radenovic et al.): p = 1 is sap,
//         p -> infinity tends to max pooling.
// Every product is one BLAS GEMM per image (memory O(S*N + N*D)); outputs are the raw pooled vectors, NOT
// L2-normalised (the reference's aggFt(avg) returns the plain mean; normalise before PCA / search, as its
// normalizeFeat does). An empty region gives a zero row (the reference's mean of nothing is NaN, which no index
// accepts).
#pragma once

#include <vector>

#include "io/caches.h"
#include "segments/regions.h"

namespace vpr {

// The patch features L2-normalised per patch (F.normalize, eps 1e-12): [N, D] row-major, the T of sap/gap/gem.
std::vector<float> NormalizedPatchFeatures(const FeatureGrid& grid);

// features: [N, D] row-major (normalised: see above); regions: S x N. out: [S, D].
void SegmentAveragePool(const float* features, int num_patches, int dim, const RegionSet& regions, double* out);
std::vector<double> SegmentAveragePool(const std::vector<float>& features, int dim, const RegionSet& regions);
// GAP: [D], the mean over all N patches.
std::vector<double> GlobalAveragePool(const std::vector<float>& features, int dim);

// GeM over signed features (DINOv2 value features are signed, unlike the post-ReLU CNN activations GeM was
// designed for). kSigned (default): the signed power x -> sign(x)|x|^p before pooling and its inverse after, so
// p = 1 is exactly the average and large p tends to the value of largest magnitude (signed). kClamp: Radenovic's
// x -> max(x, 1e-6)^p (cnnimageretrieval's gem), so large p tends to max pooling, but p = 1 is the average of the
// clamped values. Powers are taken of x / max_q |x_q,d| (per image and dimension) and scaled back, so that
// |x|^p does not underflow for p up to about 100 on unit-norm features; p must be finite and >= 1.
enum class GemNegatives { kSigned, kClamp };
struct GemOptions {
  double p = 3.0;
  GemNegatives negatives = GemNegatives::kSigned;
  void Check() const;  // ConfigError naming aggregation_options.p
};
void GemPool(const float* features, int num_patches, int dim, const RegionSet& regions, const GemOptions& options,
             double* out);
std::vector<double> GemPool(const std::vector<float>& features, int dim, const RegionSet& regions,
                            const GemOptions& options);

// Naive per-region, per-patch, per-dimension loops of the same definitions, for tests only.
std::vector<double> SegmentAveragePoolNaive(const std::vector<float>& features, int dim, const RegionSet& regions);
std::vector<double> GemPoolNaive(const std::vector<float>& features, int dim, const RegionSet& regions,
                                 const GemOptions& options);

}  // namespace vpr
