// One pipeline configuration on one dataset, end to end (SPEC section 2): descriptors of both splits
// (streamed image by image on a thread pool, bounded memory), PCA fit on sampled database segments (SPEC 1.4),
// exact segment search, segment -> image ranking, Recall@K, and a JSON result carrying the canonical
// configuration string, the dataset, all options and seeds, counts, storage and time per stage.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

#include "datasets/dataset.h"
#include "eval/recall.h"
#include "experiment/artifacts.h"
#include "experiment/config.h"
#include "rank/rank.h"

namespace vpr {

struct RunOptions {
  fs::path work_dir;    // artefacts for resuming (empty: keep nothing on disk)
  fs::path output;      // result JSON (empty: not written)
  int threads = 0;      // 0: ResolveThreads()
  int64_t part_bytes = 256ll << 20;  // descriptor artefact part size
};

struct RunOutput {
  nlohmann::ordered_json result;
  SplitDescriptors db, q;
  SegmentMatches matches;
  Ranking ranking;
  RecallResult recall;
};

RunOutput RunPipeline(const Dataset& dataset, const PipelineConfig& config, const DatasetContext& ctx,
                      const RunOptions& options);

// The Recall@K table line the harness prints for a result.
std::string FormatRecallLine(const nlohmann::ordered_json& result);

}  // namespace vpr
