// Segment average pooling at mask resolution ("sap-mask"; paper section 5.3.1 / table 5: "For SAP, we upsample
// the DINOv2 features to match the resolution of our SAM masks"), as the reference's
// aggFt(avg, segment=True, upsample=True) computes it (fixture dev-sap README item 1):
//   U = bilinear upsampling (align_corners=True) of the h x w grid features to H x W = (14 h) x (14 w);
//   f(p) = U(p) / max(||U(p)||, 1e-12) per pixel;
//   mask of region s = OR of its base SAM masks (a SuperSegment, paper eq. 1), nearest-resized to H x W;
//   F[s] = mean of f(p) over the mask's pixels (a zero row for an empty mask; the reference gives NaN).
// Factorisation (never materialising U, not even one row of it): U(p) = sum_i b_i(p) g_i over the <= 4 grid
// neighbours of p, so ||U(p)||^2 = b^T Gram b needs only the dot products of neighbouring grid features, and
//   F = K G / |s|,  K[s, i] = sum_{p in s} b_i(p) / ||U(p)||   (S x N),  G the raw grid features (N x D).
// K is accumulated SAM row by SAM row (the pixels that a SAM pixel's nearest resize covers share its mask bit);
// F is one GEMM. Memory: O(S*N + N*D + S*H_sam*W_sam/8).
#pragma once

#include <vector>

#include "io/caches.h"
#include "segments/regions.h"

namespace vpr {

struct SapMaskOptions {
  int patch = 14;  // H = patch * h, W = patch * w: the DINO input size the reference upsamples to
};

// grid: raw features as stored (the upsampling precedes the normalisation); masks: the image's SAM masks
// (base segments, natural order); expansion: S x masks.count(), row s = the base masks OR-ed into region s
// (BoolMatrix::Identity for order 0; MatrixPowerBool(adjacency, o) for SuperSegments). out: [S, D].
void SapMask(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
             const SapMaskOptions& options, double* out);
std::vector<double> SapMask(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
                            const SapMaskOptions& options = {});

// The definition above with the full-resolution feature tensor materialised, for tests only (small inputs).
std::vector<double> SapMaskNaive(const FeatureGrid& grid, const ImageMasks& masks, const BoolMatrix& expansion,
                                 const SapMaskOptions& options = {});

// torch's bilinear align_corners=True source coordinate of output index dst (float32 as ATen computes it):
// the lower input index, the upper one (clamped) and the weight of the upper one.
struct LinearTap {
  int i0 = 0, i1 = 0;
  float w1 = 0;
};
LinearTap AlignCornersTap(int dst, int in_size, int out_size);

}  // namespace vpr
