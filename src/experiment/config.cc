#include "experiment/config.h"

#include <algorithm>
#include <set>

#include "search/index.h"
#include "util/error.h"
#include "util/strings.h"

namespace vpr {

void RegionsConfig::Check() const {
  if (source != "sam" && source != "global") ThrowConfig("regions.source: '{}' is not one of sam, global", source);
  if (source == "global" && order != 0)
    ThrowConfig("regions.order: {} has no meaning with regions.source = global (one region, no neighbours): use 0", order);
  if (order < 0 || order > 16) ThrowConfig("regions.order: {} must be in [0, 16]", order);
  if (small_image_rule != "code" && small_image_rule != "corrected")
    ThrowConfig("regions.small_image_rule: '{}' is not one of code, corrected", small_image_rule);
}

void PcaConfig::Check() const {
  if (!enabled) return;
  if (components < 1) ThrowConfig("pca.components: {} must be >= 1", components);
  if (max_samples < 1) ThrowConfig("pca.max_samples: {} must be >= 1", max_samples);
  if (solver != "auto" && solver != "exact" && solver != "randomized")
    ThrowConfig("pca.solver: '{}' is not one of auto, exact, randomized", solver);
  if (precision != "float32" && precision != "float64")
    ThrowConfig("pca.precision: '{}' is not one of float32, float64", precision);
  if (model.find('|') != std::string::npos || model.find(':') != std::string::npos)
    ThrowConfig("pca.model: '{}' may not contain '|' or ':'", model);
}

void IndexConfig::Check() const {
  if (spec.empty() || spec.find('|') != std::string::npos) ThrowConfig("index.spec: '{}' is not a valid index spec", spec);
  if (search_k < 1) ThrowConfig("index.search_k: {} must be >= 1", search_k);
}

void EvalConfig::Check() const {
  if (recall_at.empty()) ThrowConfig("eval.recall_at: at least one K is needed");
  for (int k : recall_at)
    if (k < 1) ThrowConfig("eval.recall_at: K = {} must be >= 1", k);
  if (queries_without_positives != "auto" && queries_without_positives != "skip" && queries_without_positives != "all")
    ThrowConfig("eval.queries_without_positives: '{}' is not one of auto, skip, all", queries_without_positives);
}

void PipelineConfig::Check() const {
  if (backbone.empty() || backbone.find('|') != std::string::npos) ThrowConfig("backbone: '{}' is not valid", backbone);
  if (vocabulary.empty() || vocabulary.find('|') != std::string::npos)
    ThrowConfig("vocabulary: '{}' is not valid (domain, map, or a path)", vocabulary);
  if (aggregation != "vlad-hard") ThrowConfig("aggregation: '{}' is not one of vlad-hard", aggregation);
  regions.Check();
  pca.Check();
  index.Check();
  ranking.Check();
  eval.Check();
  try {
    (void)MakeIndex(index.spec, 8);  // parse the spec now, not after hours of descriptors
  } catch (const ConfigError& e) {
    ThrowConfig("index.spec: {}", e.what());
  }
  if (ranking.segments_per_query > index.search_k)
    ThrowConfig("ranking.segments_per_query = {} exceeds index.search_k = {}", ranking.segments_per_query,
                index.search_k);
}

int EffectiveTopK(const PipelineConfig& c) {
  return std::max(c.ranking.top_k, *std::max_element(c.eval.recall_at.begin(), c.eval.recall_at.end()));
}

namespace {

std::string PcaToken(const PcaConfig& p) {
  if (!p.enabled) return "off";
  std::string head = fmt::format("{}{}", p.components, p.whiten ? "w" : "");
  const std::string prec = p.precision == "float32" ? "f32" : "f64";
  if (!p.model.empty()) return fmt::format("{}:model:{}:{}", head, p.model, prec);
  return fmt::format("{}:fit:s{}:m{}:{}:{}", head, p.seed, p.max_samples, p.solver, prec);
}

std::string VocabToken(const std::string& v) {
  return v == "domain" || v == "map" ? v : "file:" + v;
}

}  // namespace

std::string PipelineConfig::DescriptorKey() const {
  // Everything that changes the per-segment descriptors (not search, ranking or evaluation).
  return fmt::format("{}|vocab={}|regions={}|order={}|small={}|agg={}|pca={}", backbone, VocabToken(vocabulary),
                     regions.source, regions.order, regions.small_image_rule, aggregation, PcaToken(pca));
}

std::string PipelineConfig::PcaKey() const {
  // The fit does not depend on the transform's precision.
  PcaConfig fit = pca;
  fit.precision = "float64";
  return fmt::format("{}|vocab={}|regions={}|order={}|small={}|agg={}|pcafit={}", backbone, VocabToken(vocabulary),
                     regions.source, regions.order, regions.small_image_rule, aggregation, PcaToken(fit));
}

std::string PipelineConfig::CanonicalString() const {
  std::vector<std::string> ks;
  for (int k : eval.recall_at) ks.push_back(std::to_string(k));
  return fmt::format("{}|index={}:k{}|rank={}:{}:{}:{}|top={}|recall={}:{}", DescriptorKey(), index.spec,
                     index.search_k, ranking.method, ranking.normalization, ranking.segments_per_query, ranking.ties,
                     ranking.top_k, eval.queries_without_positives, Join(ks, ","));
}

PipelineConfig PipelineConfig::FromCanonicalString(const std::string& s) {
  const std::vector<std::string> tok = Split(s, '|');
  PipelineConfig c;
  if (tok.size() != 11) ThrowConfig("config string '{}' has {} fields, expected 11", s, tok.size());
  c.backbone = tok[0];
  auto value = [&](size_t i, const std::string& key) {
    const std::string prefix = key + "=";
    if (!StartsWith(tok[i], prefix)) ThrowConfig("config string field {} is '{}', expected '{}...'", i, tok[i], prefix);
    return tok[i].substr(prefix.size());
  };
  const std::string vocab = value(1, "vocab");
  c.vocabulary = StartsWith(vocab, "file:") ? vocab.substr(5) : vocab;
  c.regions.source = value(2, "regions");
  c.regions.order = static_cast<int>(ParseInt(value(3, "order"), "order"));
  c.regions.small_image_rule = value(4, "small");
  c.aggregation = value(5, "agg");
  const std::string pca = value(6, "pca");
  if (pca == "off") {
    c.pca.enabled = false;
  } else {
    const std::vector<std::string> p = Split(pca, ':');
    std::string head = p[0];
    c.pca.whiten = EndsWith(head, "w");
    if (c.pca.whiten) head.pop_back();
    c.pca.components = ParseInt(head, "pca components");
    auto prec = [&](const std::string& t) {
      if (t == "f32") return std::string("float32");
      if (t == "f64") return std::string("float64");
      ThrowConfig("config string: pca precision '{}' is not f32 or f64", t);
    };
    if (p.size() == 4 && p[1] == "model") {
      c.pca.model = p[2];
      c.pca.precision = prec(p[3]);
    } else if (p.size() == 6 && p[1] == "fit" && StartsWith(p[2], "s") && StartsWith(p[3], "m")) {
      c.pca.seed = static_cast<uint64_t>(ParseInt(p[2].substr(1), "pca seed"));
      c.pca.max_samples = ParseInt(p[3].substr(1), "pca max_samples");
      c.pca.solver = p[4];
      c.pca.precision = prec(p[5]);
    } else {
      ThrowConfig("config string: pca field '{}' is not 'off', 'N[w]:model:PATH:f32' or 'N[w]:fit:sSEED:mMAX:SOLVER:f32'",
                  pca);
    }
  }
  const std::string index = value(7, "index");
  const size_t kpos = index.rfind(":k");
  if (kpos == std::string::npos) ThrowConfig("config string: index field '{}' lacks ':k<search_k>'", index);
  c.index.spec = index.substr(0, kpos);
  c.index.search_k = static_cast<int>(ParseInt(index.substr(kpos + 2), "index search_k"));
  const std::vector<std::string> r = Split(value(8, "rank"), ':');
  if (r.size() != 4) ThrowConfig("config string: rank field '{}' is not METHOD:NORM:KPRIME:TIES", tok[8]);
  c.ranking.method = r[0];
  c.ranking.normalization = r[1];
  c.ranking.segments_per_query = static_cast<int>(ParseInt(r[2], "segments_per_query"));
  c.ranking.ties = r[3];
  c.ranking.top_k = static_cast<int>(ParseInt(value(9, "top"), "top_k"));
  const std::string rec = value(10, "recall");
  const size_t colon = rec.find(':');
  if (colon == std::string::npos) ThrowConfig("config string: recall field '{}' is not POLICY:K1,K2,...", rec);
  c.eval.queries_without_positives = rec.substr(0, colon);
  c.eval.recall_at.clear();
  for (const std::string& k : Split(rec.substr(colon + 1), ',')) c.eval.recall_at.push_back(static_cast<int>(ParseInt(k, "recall K")));
  c.Check();
  return c;
}

// ---------------- YAML ----------------

namespace {

void RejectUnknown(const YAML::Node& node, const std::string& where, const std::set<std::string>& known) {
  if (!node.IsMap()) ThrowConfig("{}: expected a mapping", where.empty() ? "pipeline" : where);
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::vector<std::string> names(known.begin(), known.end());
      ThrowConfig("{}{}: unknown key (known keys: {})", where.empty() ? "" : where + ".", key, Join(names, ", "));
    }
  }
}

template <typename T>
void Read(const YAML::Node& node, const char* key, T& out, const std::string& where) {
  if (!node[key]) return;
  try {
    out = node[key].as<T>();
  } catch (const YAML::Exception& e) {
    ThrowConfig("{}{}: cannot read '{}' as the expected type", where.empty() ? "" : where + ".", key,
                YAML::Dump(node[key]));
  }
}

}  // namespace

PipelineConfig PipelineConfig::FromYaml(const YAML::Node& node) {
  PipelineConfig c;
  if (!node || node.IsNull()) return c;
  RejectUnknown(node, "", {"backbone", "vocabulary", "regions", "aggregation", "pca", "index", "ranking", "eval"});
  Read(node, "backbone", c.backbone, "");
  Read(node, "vocabulary", c.vocabulary, "");
  Read(node, "aggregation", c.aggregation, "");
  if (const auto n = node["regions"]) {
    RejectUnknown(n, "regions", {"source", "order", "small_image_rule"});
    Read(n, "source", c.regions.source, "regions");
    if (c.regions.source == "global") {
      c.regions.order = 0;
      c.pca.enabled = false;
    }
    Read(n, "order", c.regions.order, "regions");
    Read(n, "small_image_rule", c.regions.small_image_rule, "regions");
  }
  if (const auto n = node["pca"]) {
    if (n.IsScalar()) {
      Read(node, "pca", c.pca.enabled, "");
    } else {
      RejectUnknown(n, "pca", {"enabled", "components", "whiten", "model", "seed", "max_samples", "solver", "precision"});
      Read(n, "enabled", c.pca.enabled, "pca");
      Read(n, "components", c.pca.components, "pca");
      Read(n, "whiten", c.pca.whiten, "pca");
      Read(n, "model", c.pca.model, "pca");
      Read(n, "seed", c.pca.seed, "pca");
      Read(n, "max_samples", c.pca.max_samples, "pca");
      Read(n, "solver", c.pca.solver, "pca");
      Read(n, "precision", c.pca.precision, "pca");
    }
  }
  if (const auto n = node["index"]) {
    RejectUnknown(n, "index", {"spec", "search_k"});
    Read(n, "spec", c.index.spec, "index");
    Read(n, "search_k", c.index.search_k, "index");
  }
  if (const auto n = node["ranking"]) {
    RejectUnknown(n, "ranking", {"method", "normalization", "segments_per_query", "top_k", "ties"});
    Read(n, "method", c.ranking.method, "ranking");
    Read(n, "normalization", c.ranking.normalization, "ranking");
    Read(n, "segments_per_query", c.ranking.segments_per_query, "ranking");
    Read(n, "top_k", c.ranking.top_k, "ranking");
    Read(n, "ties", c.ranking.ties, "ranking");
  }
  if (const auto n = node["eval"]) {
    RejectUnknown(n, "eval", {"recall_at", "queries_without_positives"});
    Read(n, "recall_at", c.eval.recall_at, "eval");
    Read(n, "queries_without_positives", c.eval.queries_without_positives, "eval");
  }
  c.Check();
  return c;
}

nlohmann::ordered_json PipelineConfig::ToJson() const {
  nlohmann::ordered_json j;
  j["backbone"] = backbone;
  j["vocabulary"] = vocabulary;
  j["regions"] = {{"source", regions.source}, {"order", regions.order}, {"small_image_rule", regions.small_image_rule}};
  j["aggregation"] = aggregation;
  j["pca"] = {{"enabled", pca.enabled},     {"components", pca.components}, {"whiten", pca.whiten},
              {"model", pca.model},         {"seed", pca.seed},             {"max_samples", pca.max_samples},
              {"solver", pca.solver},       {"precision", pca.precision}};
  j["index"] = {{"spec", index.spec}, {"search_k", index.search_k}};
  j["ranking"] = {{"method", ranking.method},
                  {"normalization", ranking.normalization},
                  {"segments_per_query", ranking.segments_per_query},
                  {"top_k", ranking.top_k},
                  {"ties", ranking.ties}};
  j["eval"] = {{"recall_at", eval.recall_at}, {"queries_without_positives", eval.queries_without_positives}};
  return j;
}

YAML::Node PipelineConfig::ToYaml() const {
  YAML::Node n;
  n["backbone"] = backbone;
  n["vocabulary"] = vocabulary;
  n["regions"]["source"] = regions.source;
  n["regions"]["order"] = regions.order;
  n["regions"]["small_image_rule"] = regions.small_image_rule;
  n["aggregation"] = aggregation;
  n["pca"]["enabled"] = pca.enabled;
  n["pca"]["components"] = pca.components;
  n["pca"]["whiten"] = pca.whiten;
  n["pca"]["model"] = pca.model;
  n["pca"]["seed"] = pca.seed;
  n["pca"]["max_samples"] = pca.max_samples;
  n["pca"]["solver"] = pca.solver;
  n["pca"]["precision"] = pca.precision;
  n["index"]["spec"] = index.spec;
  n["index"]["search_k"] = index.search_k;
  n["ranking"]["method"] = ranking.method;
  n["ranking"]["normalization"] = ranking.normalization;
  n["ranking"]["segments_per_query"] = ranking.segments_per_query;
  n["ranking"]["top_k"] = ranking.top_k;
  n["ranking"]["ties"] = ranking.ties;
  n["eval"]["recall_at"] = eval.recall_at;
  n["eval"]["queries_without_positives"] = eval.queries_without_positives;
  return n;
}

}  // namespace vpr
