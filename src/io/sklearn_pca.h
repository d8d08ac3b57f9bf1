// scikit-learn PCA objects as pickled by the SegVLAD code (pickle.dump of sklearn.decomposition.PCA).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr {

struct SklearnPca {
  int64_t n_components = 0, n_features = 0, n_samples = 0;
  bool whiten = false;
  std::vector<float> mean;                // [n_features]
  std::vector<float> components;          // [n_components, n_features], C order
  std::vector<float> explained_variance;  // [n_components]
  std::vector<float> explained_variance_ratio;  // [n_components] (may be empty)
  std::vector<float> singular_values;           // [n_components] (may be empty)
  double noise_variance = 0.0;
  std::string svd_solver = "arpack";
  std::string dtype = "float32";          // dtype of the arrays in the file (values are converted to float32)
  std::string sklearn_version;            // _sklearn_version of the pickle, if present
};

SklearnPca LoadSklearnPca(const fs::path& path);
// Writes a pickle that scikit-learn can load as a fitted PCA (and that LoadSklearnPca reads back).
void SaveSklearnPca(const fs::path& path, const SklearnPca& pca);

}  // namespace vpr
