// Building a VLAD vocabulary (SPEC 1.3; AnyLoc's recipe the SegVLAD release reuses): cosine k-means
// (aggregate/kmeans.h) on L2-normalised database patch features, written as c_centers.pt (torch.save format,
// readable by torch.load and by Vocabulary::Load).
//   map vocabulary    : one source, the dataset's own database features, with the code's sampling rule: more
//                       than 2000 images -> a 30% sample of the images (seeded, default 42) and a [::2, ::2]
//                       spatial subsample of each grid; otherwise every patch of every image;
//   domain vocabulary : several sources (indoor: Baidu, Gardens, 17Places; urban: Oxford RobotCar, St Lucia,
//                       Pitts30k every 4th image; aerial: Nardo-Air, VPAir every 2nd), every patch.
// Our image sample is drawn with util/splitmix.h, not numpy's RandomState(42): the rule is the code's, the
// particular 30% is not. Features are read image by image; memory is the collected rows (rows x D float32):
// bound it with max_samples (a seeded uniform sample of the rows, chosen before reading).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aggregate/kmeans.h"
#include "aggregate/vocabulary.h"
#include "util/fs.h"

namespace vpr {

struct VocabularySource {
  fs::path features;                // a {dataset}_r_dino_{W}.h5 cache (SPEC 1.2)
  std::vector<std::string> images;  // empty: every image of the cache, natural order
  int image_step = 1;               // every n-th image of that list (domain vocabularies)
  bool map_rule = false;            // apply the map sampling rule above
};

struct VocabularyBuildOptions {
  int clusters = 32;
  int iterations = 100;             // fast_pytorch_kmeans' default max_iter
  int64_t max_samples = 0;          // 0: every collected row
  uint64_t seed = 42;               // image sample, row sample and k-means initialisation
  // The map rule's constants (SPEC 1.3), options only so tests can use small numbers.
  int map_image_threshold = 2000;
  double map_image_fraction = 0.3;
  int map_spatial_stride = 2;
  int threads = 0;                  // 0: ResolveThreads(); results do not depend on it
  void Check() const;               // ConfigError naming the field
};

struct VocabularyRows {
  int dim = 0;
  int64_t images = 0;
  std::vector<float> rows;  // [n, dim], L2-normalised
  int64_t count() const { return dim ? static_cast<int64_t>(rows.size()) / dim : 0; }
};

// The rows k-means sees, per the rules above. Throws naming the file and image for a D that differs between
// sources or images, and for a source without images.
VocabularyRows CollectVocabularyRows(const std::vector<VocabularySource>& sources, const VocabularyBuildOptions& o);

// Collect + k-means; `fit` (optional) receives the cluster sizes and iterations.
Vocabulary BuildVocabulary(const std::vector<VocabularySource>& sources, const VocabularyBuildOptions& o,
                           KMeansResult* fit = nullptr);

// c_centers.pt: a float32 [C, D] tensor (SPEC 1.3). Written atomically enough for a cache (temp + rename).
void SaveVocabulary(const Vocabulary& v, const fs::path& c_centers_pt);

}  // namespace vpr
