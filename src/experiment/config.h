// PipelineConfig: the single source of truth for a pipeline's options and their defaults (the released
// SegVLAD code's behaviour). Every result carries its canonical string, which parses back to the same struct
// (like faiss's index_factory strings); YAML keys map one to one onto the fields (docs/config.md).
#pragma once

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "rank/rank.h"

namespace vpr {

struct RegionsConfig {
  std::string source = "sam";        // sam: SAM segments (SegVLAD); global: one region = whole image (AnyLoc)
  int order = 3;                     // SuperSegment neighbourhood order o (paper eq. 1); 0 = segments alone
  std::string small_image_rule = "code";  // < 4 masks: code (released code's rule) | corrected (adjacency.h)
  void Check() const;
};

struct PcaConfig {
  bool enabled = true;
  int64_t components = 1024;
  bool whiten = true;
  std::string model;                 // sklearn PCA pickle to apply; empty = fit on the database (SPEC 1.4)
  uint64_t seed = 42;                // sampling of database segments (and the randomized solver)
  int64_t max_samples = 50000;       // SPEC 1.4: per-image ratio min(1, max_samples / database segments)
  std::string solver = "auto";       // auto | exact | randomized
  std::string precision = "float64"; // float64 (the reference's arithmetic, exact parity) | float32 (about 2x faster)
  void Check() const;
};

struct IndexConfig {
  std::string spec = "flat";         // exact flat L2 (faiss IndexFlatL2 semantics); see search/index.h
  int search_k = 200;                // the code searches 200 and keeps the first segments_per_query
  void Check() const;
};

struct EvalConfig {
  std::vector<int> recall_at = {1, 5, 10};
  std::string queries_without_positives = "auto";  // auto (the dataset's convention) | skip | all
  void Check() const;
};

struct PipelineConfig {
  std::string backbone = "dinov2_vitg14";  // which caches of the dataset (dinov2_vitg14 | dinov2_vitb14_nv | ...)
  std::string vocabulary = "domain";       // domain | map | a path to a c_centers.pt
  RegionsConfig regions;
  std::string aggregation = "vlad-hard";
  PcaConfig pca;
  IndexConfig index;
  RankingOptions ranking;
  EvalConfig eval;

  void Check() const;
  // e.g. "dinov2_vitg14|vocab=domain|regions=sam|order=3|small=code|agg=vlad-hard|
  //       pca=1024w:fit:s42:m50000:auto:f64|index=flat:k200|rank=simw:global:50:numpy|top=10|recall=auto:1,5,10"
  std::string CanonicalString() const;
  static PipelineConfig FromCanonicalString(const std::string& s);
  // The prefix of the canonical string that determines the descriptors (cache keys of artefacts).
  std::string DescriptorKey() const;
  std::string PcaKey() const;

  // Unknown keys are errors naming them. Defaults that depend on other keys: with regions.source = global
  // (AnyLoc), regions.order defaults to 0 and pca.enabled to false (SPEC 2.1: "no PCA by default").
  static PipelineConfig FromYaml(const YAML::Node& node);
  YAML::Node ToYaml() const;
  nlohmann::ordered_json ToJson() const;  // the same keys, typed
};

// The ranking's top_k follows the largest Recall@K requested unless set explicitly.
int EffectiveTopK(const PipelineConfig& c);

}  // namespace vpr
