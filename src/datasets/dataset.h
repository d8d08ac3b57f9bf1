// A dataset as the pipeline sees it: database and query image names (natural order, the keys of the cache
// files), the ground truth, the cache files per backbone and the vocabularies. Built from a YAML descriptor
// (datasets/NAME.yaml, schema in docs/dataset-yaml.md) by the adapter the descriptor names
// (docs/adding-a-dataset.md lists them).
#pragma once

#include <yaml-cpp/yaml.h>

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "eval/revisitop.h"
#include "util/fs.h"

namespace vpr {

struct GroundTruth {
  std::vector<std::vector<int64_t>> positives;  // per query: sorted database indices
  std::vector<std::vector<int64_t>> junk;       // per query (empty vectors when the protocol has no junk)
  std::string rule;         // how positives were made, e.g. "utm-radius", "pose-3d-radius", "index-pairs"
  double radius = 0.0;      // the rule's radius (metres, frames), 0 when not applicable
  std::string radius_unit;  // "m", "frames", ""
  std::string source;       // the file(s) it was read from
  // How Recall@K counts queries without positives (SPEC 2 step 10): "skip" (SegVLAD code: denominator =
  // queries with positives) or "all" (VG convention). Copied from the descriptor so every result records it.
  std::string queries_without_positives = "skip";
  std::string notes;        // adapter remarks worth recording (e.g. "angle filter 20 deg")
  // revisitop datasets only: the protocol that made positives/junk, the per-query labels (database indices
  // in natural order) so that every protocol can be evaluated, and the query boxes (x1 y1 x2 y2).
  std::string protocol;
  std::vector<revisitop::QueryLabels> labels;
  std::vector<std::array<double, 4>> query_boxes;

  size_t num_queries() const { return positives.size(); }
  size_t num_with_positives() const;
  bool has_junk() const;
  // One line for logs and results, e.g. "utm-radius 25 m, 6816 queries (6816 with positives), skip".
  std::string Describe() const;
};

// The four cache files of one backbone (SPEC 1.1, 1.2), plus the PCA pickles of SPEC 1.4 (which may not
// exist yet: the harness can fit its own).
struct CacheFiles {
  fs::path db_masks, q_masks, db_features, q_features;
  std::string features_dataset = "ift_dino";
  fs::path pca_domain, pca_map;
  // Mask resolution of these masks caches when it is not the dataset's sam_size (`caches.B.sam_size`, e.g.
  // FastSAM at 480x640 in supplementary table 10); 0 = the dataset's.
  int sam_width = 0, sam_height = 0;
};

// An object-of-interest query (SPEC 2.1, Baidu OOI): one object in a query image, rasterised at the SAM
// resolution. Format of the annotation file: docs/adding-a-dataset.md, section "Object-of-interest queries".
struct OoiObject {
  std::string id;                // annotation id (unique)
  std::string image;             // the query image (cache key) holding the object
  std::string shape;             // "box" | "polygon" | "mask" (how it was annotated)
  int width = 0, height = 0;     // SAM resolution of `mask`
  std::vector<uint8_t> mask;     // [height, width] 0/1, row-major
  int64_t area() const;          // pixels on
};

struct Dataset {
  std::string name;
  fs::path root;        // resolved dataset folder
  fs::path descriptor;  // the YAML it came from (empty for inline descriptors)
  std::string adapter;
  std::vector<std::string> db_images, q_images;  // cache keys (file names with extension)
  GroundTruth gt;
  int image_width = 640, image_height = 480;  // DINO input size
  int sam_width = 320, sam_height = 240;      // SAM size (masks)
  std::map<std::string, CacheFiles> caches;   // by backbone name ("dinov2_vitg14", "dinov2_vitb14_nv", ...)
  std::string domain_vocabulary, map_vocabulary;  // vocabulary names (e.g. "urban", "pitts") or paths
  std::string queries_without_positives = "skip";  // recall denominator default for this dataset: skip | all
  std::string evaluation = "recall";               // "recall", or "revisitop" (mAP, mP@k, R@K without junk)
  std::optional<int64_t> expected_db, expected_queries;  // SPEC section 3 counts, for `datasets check`

  // Where the image files are (for `datasets check`): the folder of a folder image list, or the descriptor's
  // db_dir / q_dir; empty when unknown. The image list specs as written in the descriptor.
  fs::path db_dir, q_dir;
  std::string db_images_spec, q_images_spec;
  std::vector<OoiObject> objects;  // OOI datasets: one per query (q_images[i] == objects[i].image)
  std::string description;         // free text from the descriptor
  YAML::Node resolved;             // the descriptor after `extends` merging (for results and debugging)

  const CacheFiles& Caches(const std::string& backbone) const;  // throws naming the known backbones
};

// The dataset as one backbone's caches see it: `ds` itself, or (when that backbone's masks have their own
// sam_size) a copy in `storage` with that mask size. ConfigError for object-of-interest datasets, whose
// annotations are rasterised at the dataset's sam_size.
const Dataset& WithMaskSize(const Dataset& ds, const std::string& backbone, std::optional<Dataset>* storage);

struct DatasetContext {
  fs::path data_root;        // $VPRBENCH_DATA or --data-root
  fs::path vocab_root;       // folder holding NAME/c_centers.pt (default <data_root>/cache/vocabulary/dinov2_vitg14/l31_value_c32)
  fs::path descriptors_dir;  // the project's datasets/ folder (YAML descriptors by name)
};

// The context from command-line values (empty = not given) with the environment as fallback:
// data root: option, else $VPRBENCH_DATA; vocabulary root: option, else $VPRBENCH_VOCAB_ROOT, else empty
// (= the default under the data root); descriptors: option, else $VPRBENCH_DATASETS, else
// DefaultDescriptorsDir().
DatasetContext MakeDatasetContext(const std::string& data_root = "", const std::string& datasets_dir = "",
                                  const std::string& vocab_root = "");
// The datasets/ folder of the source tree this library was built from.
fs::path DefaultDescriptorsDir();

// `node` is a dataset name or alias (looked up in descriptors_dir, case-insensitive), a path to a descriptor
// YAML, or an inline mapping. A mapping with `extends: NAME_OR_PATH` (or a mapping without `adapter` whose
// `name` is a known dataset) is merged over that descriptor, so a run configuration can override single
// keys, e.g. {name: 17places, ground_truth: {window: 5}}.
Dataset LoadDataset(const YAML::Node& node, const DatasetContext& ctx);
Dataset LoadDatasetFile(const fs::path& yaml_path, const DatasetContext& ctx);
// The descriptor after resolving names, files and `extends` (what LoadDataset parses). `file` receives the
// descriptor file (empty for inline mappings).
YAML::Node ResolveDescriptor(const YAML::Node& node, const DatasetContext& ctx, fs::path* file = nullptr);
// Names of the descriptors in ctx.descriptors_dir (their `name` fields, sorted).
std::vector<std::string> KnownDatasets(const DatasetContext& ctx);
// Resolves a vocabulary name or path to a c_centers.pt path for a backbone (NV-finetuned names get the
// "NVFinetuned" suffix, as in the SegVLAD release).
fs::path ResolveVocabulary(const Dataset& ds, const std::string& which /* domain | map | path */,
                           const std::string& backbone, const DatasetContext& ctx);

// What a result records about its dataset: name, adapter, counts, the positive rule and radius, how queries
// without positives are counted, the evaluation and the protocol.
nlohmann::json DatasetSummary(const Dataset& ds);

// Adapter names with a one-line summary each (for `vprbench datasets list --adapters` and the docs).
std::vector<std::pair<std::string, std::string>> KnownAdapters();

// OOI datasets: the ids of the objects (queries) without any positive, in query order (the adapter also
// logs them and lists them in gt.notes; results should report the count and the names).
std::vector<std::string> ObjectsWithoutPositives(const Dataset& ds);

}  // namespace vpr
