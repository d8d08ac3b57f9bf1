// PipelineConfig: the single source of truth for a pipeline's options and their defaults (the released
// SegVLAD code's behaviour). One table of fields (ConfigFields(), config.cc) drives the YAML keys, the JSON
// "options" of a result, ToYaml, the known-key errors, the canonical string, the CLI help and the docs check,
// so a new option is one struct member plus one table row. Every result carries the canonical string, which
// parses back to the same struct (like faiss's index_factory strings).
#pragma once

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "aggregate/aggregator.h"
#include "aggregate/pca.h"
#include "describe/describer.h"
#include "rank/rank.h"
#include "segments/region_source.h"
#include "util/enum.h"

namespace vpr {

struct PcaConfig {
  bool enabled = true;         // default false with regions.source global / precomputed
  std::string model;           // sklearn PCA pickle to apply; empty = fit on the database (SPEC 1.4)
  // The fit (components, whiten, solver, seed, ...); `threads` is set by the pipeline, never by a config.
  PcaFitOptions fit;
  int64_t max_samples = 50000;  // SPEC 1.4: per-image ratio min(1, max_samples / database segments)
  PcaPrecision precision = PcaPrecision::kFloat64;  // float64: the reference's arithmetic (exact parity)
  bool factorised = true;  // vlad-hard: project per-cluster residuals (aggregate/vlad_pca.h); false: VLAD, then PCA
  bool operator==(const PcaConfig&) const = default;
};

struct IouFilterConfig {
  double psi = 1.0;  // paper 5.5: drop a database SuperSegment whose IoU with a larger kept one exceeds psi
  bool operator==(const IouFilterConfig&) const = default;
};

struct IndexConfig {
  std::string spec = "flat";  // exact flat L2 (faiss IndexFlatL2 semantics); see search/index.h
  int search_k = 200;         // the code searches 200 and keeps the first segments_per_query
  bool operator==(const IndexConfig&) const = default;
};

enum class QueriesWithoutPositives { kAuto, kSkip, kAll };
template <>
struct EnumNames<QueriesWithoutPositives> {
  static constexpr std::pair<QueriesWithoutPositives, std::string_view> kNames[] = {
      {QueriesWithoutPositives::kAuto, "auto"}, {QueriesWithoutPositives::kSkip, "skip"},
      {QueriesWithoutPositives::kAll, "all"}};
};
// R@K on ground truths with junk (ROxford/RParis): junk images removed from the ranking, or counted as misses.
enum class JunkRule { kRemove, kMiss };
template <>
struct EnumNames<JunkRule> {
  static constexpr std::pair<JunkRule, std::string_view> kNames[] = {{JunkRule::kRemove, "remove"},
                                                                     {JunkRule::kMiss, "miss"}};
};
// The Hard protocol's easy images: junk (revisitop's mAP convention) or misses (what table 2's RParis Hard
// R@1 of 4.3-18.6 against Medium 94.3-98.5 fits; docs/config.md).
enum class EasyInHard { kJunk, kMiss };
template <>
struct EnumNames<EasyInHard> {
  static constexpr std::pair<EasyInHard, std::string_view> kNames[] = {{EasyInHard::kJunk, "junk"},
                                                                       {EasyInHard::kMiss, "miss"}};
};

struct EvalConfig {
  std::vector<int> recall_at = {1, 5, 10};
  QueriesWithoutPositives queries_without_positives = QueriesWithoutPositives::kAuto;  // auto: the dataset's
  JunkRule junk = JunkRule::kRemove;
  EasyInHard easy_in_hard = EasyInHard::kMiss;
  bool operator==(const EvalConfig&) const = default;
};

// vocabulary: build-map / build-domain (SPEC 1.3; aggregate/vocab_build.h).
struct VocabularyBuildConfig {
  int clusters = 32;
  int iterations = 100;
  int64_t max_samples = 0;          // 0: every collected row
  uint64_t seed = 42;
  std::vector<std::string> domain;  // build-domain: dataset names, NAME@N = every N-th database image
  bool operator==(const VocabularyBuildConfig&) const = default;
};

struct PipelineConfig {
  std::string backbone = "dinov2_vitg14";  // which caches of the dataset (dinov2_vitg14 | dinov2_vitb14_nv | ...)
  // domain | map (the dataset descriptor's files) | a path to a c_centers.pt | build-map | build-domain
  std::string vocabulary = "domain";
  VocabularyBuildConfig vocabulary_options;
  RegionOptions regions;
  AggregationOptions aggregation;
  IouFilterConfig iou_filter;
  PcaConfig pca;
  IndexConfig index;
  RankingOptions ranking;
  EvalConfig eval;
  bool operator==(const PipelineConfig&) const = default;

  // The defaults for a region source: every field at its default given `source` (order 0 and no PCA for
  // global, ...: the dependent defaults of ConfigFields()).
  static PipelineConfig Defaults(RegionSourceKind source);
  bool BuildsVocabulary() const { return vocabulary == "build-map" || vocabulary == "build-domain"; }

  void Check() const;
  // e.g. "dinov2_vitg14|regions=sam|order=3|small=code|agg=vlad-hard|vocab=domain|iou=1|
  //       pca=1024:w:fit:s42:m50000:auto:q10:o-1:x8000:float64|index=flat:k200|rank=simw:global:50:numpy|top=10|
  //       recall=auto:1,5,10|junk=remove:easy-miss"
  // Fields that do not apply (pca.* with PCA off, aggregation_options.p unless gem, ...) are left out.
  std::string CanonicalString() const;
  static PipelineConfig FromCanonicalString(const std::string& s);
  // The fields left out of the canonical string reset to their defaults: FromCanonicalString(CanonicalString())
  // == Normalized().
  PipelineConfig Normalized() const;
  // The groups of the canonical string that determine the descriptors (cache keys of artefacts): those up to
  // and including "pca", without "iou" (the database is stored unfiltered, experiment/iou_tables.h).
  std::string DescriptorKey() const;
  std::string PcaKey() const;

  // Unknown keys are errors naming them; keys not given take their (dependent) defaults.
  static PipelineConfig FromYaml(const YAML::Node& node);
  YAML::Node ToYaml() const;
  nlohmann::ordered_json ToJson() const;  // the same keys, typed

  // The describer's options for one split (object queries: the database side is SAM or global, table 4).
  DescribeOptions DescribeFor(bool query) const;
};

// The ranking's top_k follows the largest Recall@K requested unless set explicitly.
int EffectiveTopK(const PipelineConfig& c);

// One row of the field table (config.cc). Functions are type-erased over the member's type.
struct ConfigField {
  std::string key;      // YAML path, e.g. "regions.order"
  std::string group;    // canonical string group ("" = the leading bare group)
  std::string meaning;  // one line for docs and help
  std::function<bool(const PipelineConfig&)> applies;  // in the canonical string for this configuration
  std::function<void(PipelineConfig&)> set_default;    // the default given the other fields
  std::function<std::string(const PipelineConfig&)> text;  // canonical / help text of the value
  std::function<void(PipelineConfig&, const std::string&)> parse_text;
  std::function<std::string(const PipelineConfig&)> value_text;  // the plain value ("42", "auto", "1,5,10")
  // Flags whose one state has no token: sets that state and returns true unless `next` is the other state's.
  std::function<bool(PipelineConfig&, const std::string* next)> absent;
  std::function<void(PipelineConfig&, const YAML::Node&)> from_yaml;
  std::function<YAML::Node(const PipelineConfig&)> to_yaml;
  std::function<nlohmann::ordered_json(const PipelineConfig&)> to_json;
  std::function<bool(const PipelineConfig&, const PipelineConfig&)> equal;
};
const std::vector<ConfigField>& ConfigFields();

// "key  default  meaning" lines for every pipeline key (the CLI help).
std::string ConfigKeysHelp();

}  // namespace vpr
