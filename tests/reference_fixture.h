// Access to the SegVLAD reference fixture (tests/data/segvlad-reference/dev): the inputs in the original
// layout and what the original Python code computed on them (README.md beside the data lists every field).
#pragma once

#include <fmt/format.h>

#include <memory>
#include <string>
#include <vector>

#include "io/caches.h"
#include "io/hdf5.h"
#include "io/sklearn_pca.h"

namespace vpr::test {

class ReferenceFixture {
 public:
  static const ReferenceFixture& Get();  // opened once per test binary

  fs::path dir, inputs;
  fs::path db_masks, q_masks, db_features, q_features, vocabulary;
  int image_w = 224, image_h = 168, sam_w = 112, sam_h = 84, grid_h = 12, grid_w = 16, dim = 64;
  std::vector<std::string> db_names, q_names;
  std::vector<std::vector<int64_t>> positives;          // per query, sorted
  std::vector<int64_t> db_offsets, q_offsets;           // [n+1]
  std::vector<int64_t> db_image, q_image;               // segment -> image
  h5::File out;                                         // reference_outputs.h5

  // The reference's fitted PCA of order `order` (pca/o<order>/ of reference_outputs.h5): whitening, fitted on
  // the 533 db segments.
  SklearnPca Pca(int order) const;
  const std::vector<std::string>& names(const std::string& split) const { return split == "db" ? db_names : q_names; }
  const std::vector<int64_t>& offsets(const std::string& split) const { return split == "db" ? db_offsets : q_offsets; }
  const fs::path& masks(const std::string& split) const { return split == "db" ? db_masks : q_masks; }
  const fs::path& features(const std::string& split) const { return split == "db" ? db_features : q_features; }
};

}  // namespace vpr::test
