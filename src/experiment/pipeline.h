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

// Images [begin, end) of a split; end < 0: to the end of the split.
struct ImageRange {
  int64_t begin = 0, end = -1;
};

// The `index`-th (0-based) of `count` nearly equal image ranges of a split of n images, with boundaries at the
// descriptor groups (multiples of 4 images), so that pieces group images exactly as one run does.
ImageRange ShardRange(int64_t n, int index, int count);

struct RunOptions {
  fs::path work_dir;    // artefacts for resuming (empty: keep nothing on disk)
  fs::path output;      // result JSON (empty: not written)
  int threads = 0;      // 0: ResolveThreads()
  int64_t part_bytes = 256ll << 20;  // descriptor artefact part size
  bool fresh = false;   // recompute everything, overwriting artefacts in work_dir
  bool keep_descriptors = true;  // keep RunOutput::db/q data (false frees them once the index holds them)
  // Pieces of a sharded run (experiment/shard.h) stop early, leaving their artefacts in work_dir: after the PCA
  // (kPca), or after describing db_range and q_range (kDescriptors). RunOutput::result stays empty.
  enum class Until { kResult, kPca, kDescriptors };
  Until until = Until::kResult;
  ImageRange db_range, q_range;  // kDescriptors only
  int64_t max_memory = 0;        // bytes; > 0: refuse to start when the memory estimate exceeds it
};

// The estimated peak memory of a run, by part (--max-memory): the larger of its PCA-fit phase and its
// describe-and-search phase (the PCA's training matrix is freed before describing).
struct MemoryEstimate {
  struct Part {
    std::string phase, what;
    double bytes = 0;
  };
  std::vector<Part> parts;
  double Phase(const std::string& phase) const;
  double peak() const;
  std::string Describe() const;  // "describe and search 1.2 GiB (database descriptors 5,000 x 1,024 float32 ...)"
};
MemoryEstimate EstimateRunMemory(const Dataset& dataset, const PipelineConfig& config, const DatasetContext& ctx,
                                 const RunOptions& options);
// Throws vpr::Error with the estimate and its parts when it exceeds options.max_memory (> 0); `what` names the
// cell in the message.
void CheckMemoryLimit(const MemoryEstimate& estimate, int64_t max_memory, const std::string& what);

struct RunOutput {
  nlohmann::ordered_json result;
  SplitDescriptors db, q;
  SegmentMatches matches;
  Ranking ranking;
  RecallResult recall;
};

RunOutput RunPipeline(const Dataset& dataset, const PipelineConfig& config, const DatasetContext& ctx,
                      const RunOptions& options);

// Everything a result depends on: the canonical configuration, the image lists, the cache, vocabulary and
// PCA files (path, size, mtime), the ground truth and the artefact format. Results carry it as "run_id"; a
// stored result is reused only when its run_id matches.
std::string RunIdentity(const Dataset& dataset, const PipelineConfig& config, const DatasetContext& ctx);

// Where RunPipeline keeps a cell's artefacts under `work_dir`: the descriptors (and search results) folder,
// keyed by the data files and the descriptor prefix of the canonical string, and the fitted-PCA folder.
// Cells with equal folders share those artefacts (the experiment runner schedules them one after another).
struct CellArtefacts {
  fs::path descriptors, pca;
  fs::path vocabulary, pca_model, precomputed;  // the input files the cell reads besides the caches (or empty)
};
CellArtefacts CellArtefactDirs(const Dataset& dataset, const PipelineConfig& config, const DatasetContext& ctx,
                              const fs::path& work_dir);

// Relative paths in a pipeline configuration (vocabulary file, pca.model) are relative to the dataset root.
fs::path ResolveDatasetPath(const fs::path& p, const Dataset& dataset);

// The Recall@K table line the harness prints for a result.
std::string FormatRecallLine(const nlohmann::ordered_json& result);

}  // namespace vpr
