// Precomputed global descriptors of baseline methods (SPEC 1.5; CosPlace, MixVPR, EigenPlaces, SALAD, AnyLoc,
// ...), produced by those methods' own code and evaluated by vprbench (`regions.source: precomputed`).
// Our format, "vprbench-global/1", an HDF5 file (docs/precomputed-descriptors.md):
//   /                 attribute  format = "vprbench-global/1"   (required)
//                     attribute  method = "salad"               (optional, free text, goes into results)
//   /db/descriptors   float32 [N_db, d]   one row per database image
//   /db/names         string  [N_db]      the image names (cache keys as the dataset lists them, e.g.
//                                         "000012.jpg" or "@0.5@...@.jpg"), same order as the rows
//   /q/descriptors    float32 [N_q, d]    queries, same d
//   /q/names          string  [N_q]
// Rows need not be normalised (the pipeline L2-normalises) nor be in the dataset's order: they are matched to
// it by name, and a name missing from the file, a name listed twice or a name the dataset does not have is an
// error naming the file, the split and the first offending name.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr {

inline constexpr const char* kGlobalDescriptorsFormat = "vprbench-global/1";

struct GlobalDescriptors {
  int dim = 0;
  std::vector<std::string> names;
  std::vector<float> data;  // [names.size(), dim]
  int64_t count() const { return static_cast<int64_t>(names.size()); }
  const float* row(int64_t i) const { return data.data() + i * dim; }
};

// split: "db" or "q". Throws naming the file and dataset for a missing or wrong format attribute, missing
// datasets, a non-2-D or non-float descriptor array, a names/rows count mismatch, non-finite values, and a d that
// differs between the splits (checked when reading "q" and "db" from one file via ReadGlobalDescriptorFile).
GlobalDescriptors ReadGlobalDescriptors(const fs::path& file, const std::string& split);
std::string ReadGlobalDescriptorsMethod(const fs::path& file);  // "" when absent

struct GlobalDescriptorFile {
  std::string method;
  GlobalDescriptors db, q;
};
GlobalDescriptorFile ReadGlobalDescriptorFile(const fs::path& file);

// Writes the format above (truncating the file).
void WriteGlobalDescriptorFile(const fs::path& file, const GlobalDescriptorFile& content);

// The rows of `d` in the order of `dataset_names` (see the matching rule above).
GlobalDescriptors MatchToImageOrder(const GlobalDescriptors& d, const std::vector<std::string>& dataset_names,
                                    const fs::path& file, const std::string& split);

}  // namespace vpr
