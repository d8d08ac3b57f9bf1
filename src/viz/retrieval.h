// What a qualitative picture shows of a run, recomputed from the caches: a result JSON records the ranked
// database images of every query ("predictions") and the configuration, not which segments matched. So the
// run is repeated (RunPipeline with the result's configuration and dataset; its artefacts are reused when the
// run's work folder is found next to the result), which gives the segment matches; the SuperSegments of an
// image are re-expanded from its masks. Nothing here writes a result.
#pragma once

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "datasets/dataset.h"
#include "experiment/config.h"
#include "experiment/pipeline.h"

namespace vpr::viz {

struct RecomputeOptions {
  std::string data_root, datasets_dir, vocab_root;  // as for `vprbench run` (empty: from the result)
  fs::path dataset;   // descriptor to use instead of the result's dataset.descriptor
  fs::path work_dir;  // artefacts to reuse; empty: <result folder>/work or its parent's, if one exists
  int threads = 0;
};

struct RecomputedRun {
  fs::path result_file;
  nlohmann::ordered_json result;
  std::string label;  // the result's "label", else its file stem
  Dataset dataset;
  PipelineConfig config;
  RunOutput out;
  std::vector<int64_t> db_image_of;  // database segment -> image
};

// The dataset a result was computed on (its descriptor, root resolved as when it ran).
Dataset ResultDataset(const nlohmann::ordered_json& result, const RecomputeOptions& options);
RecomputedRun Recompute(const fs::path& result_file, const RecomputeOptions& options);

struct MatchedPair {
  int query_segment = 0;  // row within the query image's descriptors
  int db_segment = 0;     // row within the database image's descriptors
  double similarity = 0;  // cosine similarity of the two descriptors (1 - squared L2 / 2)
};
// The best matches between query q and database image d among the K' matches that voted in the ranking,
// best first, each query and database segment used at most once.
std::vector<MatchedPair> MatchedPairs(const RecomputedRun& run, int64_t q, int64_t d, size_t max_pairs);

// The SuperSegments of one image as pixel masks at the SAM resolution (0/255): row s is the union of the base
// masks in its order-o neighbourhood (paper eq. 1). Empty when the configuration's descriptor rows are not
// the SuperSegments of the masks (region sources other than sam, or an IoU filter).
std::vector<cv::Mat> SuperSegmentMasks(const ImageMasks& masks, const RegionOptions& regions, const GridMapping& grid);
// Why SuperSegmentMasks gives nothing for this configuration ("" when it does).
std::string OverlayUnavailableReason(const PipelineConfig& config);

// The image file of a database / query image: <db_dir|q_dir>/<name> (empty path when the folder is unknown).
fs::path ImagePath(const Dataset& ds, bool query, const std::string& name);

}  // namespace vpr::viz
