// The VLAD vocabulary: C cluster centres [C, D] from a c_centers.pt (SPEC 1.3). Centres are not unit norm:
// assignment uses the normalised centres (cosine), residuals use the raw ones (SPEC section 2 step 6).
#pragma once

#include <string>
#include <vector>

#include "io/caches.h"
#include "util/fs.h"

namespace vpr {

struct Vocabulary {
  int num_clusters = 0, dim = 0;
  std::vector<float> centers;      // [C, D] as stored
  std::vector<float> normalized;   // [C, D] rows divided by max(||c||, 1e-12)
  fs::path source;

  static Vocabulary Load(const fs::path& c_centers_pt);
  static Vocabulary FromCenters(std::vector<float> centers, int num_clusters, int dim, fs::path source = {});
};

// Features of one image prepared for aggregation: L2-normalised patches (F.normalize, eps 1e-12), their hard
// cluster labels (argmax of cosine to the normalised centres; the first maximum wins, like torch.argmax) and
// residuals f - c_label (float32, as the reference).
struct AssignedFeatures {
  int num_patches = 0, dim = 0, num_clusters = 0;
  std::vector<float> features;   // [N, D] normalised
  std::vector<int> labels;       // [N]
  std::vector<float> residuals;  // [N, D]
};

AssignedFeatures AssignFeatures(const FeatureGrid& grid, const Vocabulary& vocab);

// Row-wise x / max(||x||_2, eps) in float32 with the norm accumulated in double (torch.nn.functional.normalize).
void NormalizeRowsF(float* x, int64_t rows, int64_t cols, double eps = 1e-12);
void NormalizeRowsD(double* x, int64_t rows, int64_t cols, double eps = 1e-12);

}  // namespace vpr
