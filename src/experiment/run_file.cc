#include "experiment/run_file.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>
#include <set>

#include "experiment/config.h"
#include "experiment/locks.h"
#include "experiment/pipeline.h"
#include "experiment/seal.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/strings.h"

#ifndef VPRBENCH_SOURCE_DIR
#define VPRBENCH_SOURCE_DIR "."
#endif

namespace vpr {

YAML::Node MergeYaml(const YAML::Node& base, const YAML::Node& over) {
  if (!over || over.IsNull()) return YAML::Clone(base);
  if (!base || !base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = MergeYaml(base[key], kv.second);
  }
  return out;
}

YAML::Node ParseOverride(const std::string& a) {
  const size_t eq = a.find('=');
  if (eq == std::string::npos || eq == 0) ThrowConfig("--set '{}': expected KEY=VALUE, e.g. regions.order=2", a);
  const std::vector<std::string> keys = Split(a.substr(0, eq), '.');
  YAML::Node value = YAML::Load(a.substr(eq + 1));
  for (auto it = keys.rbegin(); it != keys.rend(); ++it) {
    YAML::Node n;
    n[*it] = value;
    value = n;
  }
  return value;
}

std::string Slug(const std::string& label) {
  std::string s;
  for (char c : label) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.')
      s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (!s.empty() && s.back() != '_')
      s += '_';
  }
  while (!s.empty() && s.back() == '_') s.pop_back();
  return s.empty() ? "cell" : s;
}

std::string RecallTable(const std::vector<CellResult>& cells) {
  if (cells.empty()) return "";
  std::vector<std::string> ks;
  for (const auto& [k, v] : cells[0].result.at("recall").items()) ks.push_back(k);
  std::string out = "| configuration |";
  std::string rule = "|---|";
  for (const auto& k : ks) {
    out += " R@" + k + " |";
    rule += "---:|";
  }
  out += " DB segments | storage | ms/query |\n";
  rule += "---:|---:|---:|\n";
  out += rule;
  for (const auto& c : cells) {
    const auto& r = c.result;
    out += "| " + c.label + " |";
    for (const auto& k : ks)
      out += r.at("recall").contains(k) ? fmt::format(" {:.1f} |", 100.0 * r.at("recall").at(k).get<double>()) : " - |";
    out += fmt::format(" {} | {} | {:.3f} |\n", r.at("segments").at("database").get<int64_t>(),
                       FormatBytes(r.at("storage_bytes").get<double>()), r.at("retrieval_ms_per_query").get<double>());
  }
  return out;
}

namespace {

fs::path FromEnvOr(const char* var, const fs::path& fallback) {
  const char* v = std::getenv(var);
  return v && *v ? fs::path(v) : fallback;
}

}  // namespace

namespace {
RunPlan PlanRunFileUnguarded(const RunFileOptions& o) {
  const fs::path config_path = o.config;
  YAML::Node doc;
  try {
    doc = YAML::Load(ReadFile(config_path));
  } catch (const YAML::Exception& e) {
    ThrowConfig("'{}': YAML error at line {}, column {}: {}", config_path.string(), e.mark.line + 1, e.mark.column + 1,
                e.msg);
  }
  if (!doc.IsMap()) ThrowConfig("'{}': expected a mapping with at least 'dataset'", config_path.string());
  for (const auto& kv : doc) {
    const std::string k = kv.first.as<std::string>();
    static const std::set<std::string> known = {"name", "dataset", "data_root", "vocab_root", "pipeline",
                                                "variants", "output", "threads", "description"};
    if (!known.count(k))
      ThrowConfig("'{}': unknown key '{}' (known: name, description, dataset, data_root, vocab_root, pipeline, variants, output, threads)",
                  config_path.string(), k);
  }
  if (!doc["dataset"]) ThrowConfig("'{}': 'dataset' is required", config_path.string());
  const fs::path config_dir = fs::absolute(config_path).parent_path();

  RunPlan plan;
  plan.name = doc["name"] ? doc["name"].as<std::string>() : config_path.stem().string();
  plan.force = o.force;

  DatasetContext ctx;
  if (!o.data_root.empty())
    ctx.data_root = o.data_root;
  else if (doc["data_root"])
    ctx.data_root = config_dir / doc["data_root"].as<std::string>();
  else
    ctx.data_root = FromEnvOr("VPRBENCH_DATA", config_dir);
  ctx.data_root = fs::absolute(ctx.data_root);
  if (!o.vocab_root.empty())
    ctx.vocab_root = o.vocab_root;
  else if (doc["vocab_root"])
    ctx.vocab_root = config_dir / doc["vocab_root"].as<std::string>();
  else
    ctx.vocab_root = FromEnvOr("VPRBENCH_VOCAB_ROOT", ctx.data_root / "cache/vocabulary/dinov2_vitg14/l31_value_c32");
  ctx.descriptors_dir = !o.datasets_dir.empty() ? fs::path(o.datasets_dir)
                                                : FromEnvOr("VPRBENCH_DATASETS", fs::path(VPRBENCH_SOURCE_DIR) / "datasets");

  // A dataset given as a relative YAML path is looked up beside the config, then under the data root.
  YAML::Node ds_node = doc["dataset"];
  if (ds_node.IsScalar()) {
    const std::string s = ds_node.as<std::string>();
    if (EndsWith(s, ".yaml") || EndsWith(s, ".yml")) {
      fs::path p = s;
      if (p.is_relative()) p = PathExists(config_dir / p) ? config_dir / p : ctx.data_root / p;
      ds_node = YAML::Node(p.string());
    }
  }
  TakeWarnings();
  plan.dataset = LoadDataset(ds_node, ctx);
  plan.dataset_warnings = TakeWarnings();
  const Dataset& ds = plan.dataset;

  plan.out_dir = !o.out.empty()          ? fs::path(o.out)
                    : doc["output"] ? fs::path(doc["output"].as<std::string>())
                                    : fs::path("results") / plan.name;
  RunOptions& ro = plan.run_options;
  ro.work_dir = o.work_dir.empty() ? plan.out_dir / "work" : fs::path(o.work_dir);
  ro.threads = o.threads;
  if (ro.threads <= 0 && doc["threads"]) {
    try {
      ro.threads = doc["threads"].as<int>();
    } catch (const YAML::Exception&) {
      ThrowConfig("'{}': threads: '{}' is not an integer", config_path.string(), YAML::Dump(doc["threads"]));
    }
  }
  ro.fresh = o.force;            // --force recomputes the artefacts too
  ro.max_memory = o.max_memory;
  if (o.part_bytes > 0) ro.part_bytes = o.part_bytes;
  ro.keep_descriptors = false;   // the index holds the database; nothing else needs the descriptors

  const YAML::Node base = doc["pipeline"] ? doc["pipeline"] : YAML::Node(YAML::NodeType::Map);
  // --set overrides win over both the base and the variants.
  auto with_overrides = [&](YAML::Node n) {
    for (const auto& a : o.overrides) n = MergeYaml(n, ParseOverride(a));
    return n;
  };

  struct Cell {
    std::string label;
    PipelineConfig config;
  };
  std::vector<Cell> cells;
  if (doc["variants"]) {
    if (!doc["variants"].IsSequence()) ThrowConfig("'{}': 'variants' must be a list", config_path.string());
    size_t i = 0;
    for (const auto& v : doc["variants"]) {
      if (!v.IsMap() || !v["label"])
        ThrowConfig("'{}': variant {} needs a 'label' and pipeline keys", config_path.string(), i);
      const std::string label = v["label"].as<std::string>();
      YAML::Node over = YAML::Clone(v);
      over.remove("label");
      try {
        cells.push_back({label, PipelineConfig::FromYaml(with_overrides(MergeYaml(base, over)))});
      } catch (const ConfigError& e) {
        ThrowConfig("'{}', variant '{}': {}", config_path.string(), label, e.what());
      }
      ++i;
    }
  } else {
    try {
      cells.push_back({plan.name, PipelineConfig::FromYaml(with_overrides(base))});
    } catch (const ConfigError& e) {
      ThrowConfig("'{}': {}", config_path.string(), e.what());
    }
  }

  // Labels name the result files: they must stay distinct after slugging.
  std::map<std::string, std::string> slugs;
  for (const auto& c : cells) {
    const auto [it, fresh] = slugs.emplace(Slug(c.label), c.label);
    if (!fresh)
      ThrowConfig("'{}': variants '{}' and '{}' would both write '{}.json'; give them distinct labels",
                  config_path.string(), it->second, c.label, it->first);
  }
  for (const auto& l : o.only)
    if (std::none_of(cells.begin(), cells.end(), [&](const Cell& c) { return c.label == l; })) {
      std::vector<std::string> labels;
      for (const auto& c : cells) labels.push_back(c.label);
      ThrowConfig("--only '{}': no such variant in '{}' (labels: {})", l, config_path.string(), Join(labels, ", "));
    }
  for (const auto& cell : cells) {
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), cell.label) == o.only.end()) continue;
    plan.cells.push_back({cell.label, cell.config, plan.out_dir / (Slug(cell.label) + ".json"),
                             RunIdentity(ds, cell.config, ctx)});
  }
  plan.ctx = ctx;
  return plan;
}
}  // namespace

RunPlan PlanRunFile(const RunFileOptions& o) {
  try {
    return PlanRunFileUnguarded(o);
  } catch (const YAML::Exception& e) {
    // A value of the wrong type or form (e.g. `threads: [1]`), found by a yaml-cpp conversion.
    if (e.mark.is_null()) ThrowConfig("'{}': {} (a value of the wrong type or form)", o.config, e.msg);
    ThrowConfig("'{}': line {}, column {}: {} (a value of the wrong type or form)", o.config, e.mark.line + 1,
                e.mark.column + 1, e.msg);
  }
}

std::optional<nlohmann::ordered_json> CurrentResult(const RunPlan& plan, const RunFileCell& cell) {
  if (plan.force) return std::nullopt;
  // Same configuration, image lists, cache/vocabulary/PCA files and ground truth: nothing to recompute.
  return ReadSealedResult(cell.file, cell.run_id);
}

CellResult ComputeCell(const RunPlan& plan, const RunFileCell& cell) {
  LogInfo("{}: {}", cell.label, cell.config.CanonicalString());
  RunOptions cro = plan.run_options;
  cro.output.clear();  // written below, with the label
  TakeWarnings();      // this cell's warnings only (the dataset's are added below)
  RunOutput out = RunPipeline(plan.dataset, cell.config, plan.ctx, cro);
  nlohmann::ordered_json j;
  j["label"] = cell.label;
  j["experiment"] = plan.name;
  for (auto& [k, v] : out.result.items()) j[k] = v;
  nlohmann::ordered_json warnings = plan.dataset_warnings;
  for (const auto& w : j["warnings"]) warnings.push_back(w);
  j["warnings"] = warnings;
  WriteSealedResult(cell.file, j);
  LogInfo("{}: {}", cell.label, FormatRecallLine(j));
  CellResult r;
  r.label = cell.label;
  r.file = cell.file;
  r.result = std::move(j);
  return r;
}

RunFileSummary RunConfigFile(const RunFileOptions& o) {
  const RunPlan plan = PlanRunFile(o);
  const RunLock lock = RunLock::Acquire(plan.out_dir, RunLock::Mode::kExclusive, "vprbench run " + o.config);
  if (plan.run_options.max_memory > 0) {  // every cell to compute fits, or none starts
    for (const auto& cell : plan.cells)
      if (!CurrentResult(plan, cell))
        CheckMemoryLimit(EstimateRunMemory(plan.dataset, cell.config, plan.ctx, plan.run_options),
                         plan.run_options.max_memory, fmt::format("cell '{}' of '{}'", cell.label, o.config));
  }
  RunFileSummary summary;
  summary.name = plan.name;
  summary.dataset = plan.dataset.name;
  summary.out_dir = plan.out_dir;
  for (const auto& cell : plan.cells) {
    if (auto prev = CurrentResult(plan, cell)) {
      LogInfo("{}: result exists ({}), not recomputed", cell.label, cell.file.string());
      CellResult r;
      r.label = cell.label;
      r.file = cell.file;
      r.result = std::move(*prev);
      r.reused = true;
      summary.cells.push_back(std::move(r));
      continue;
    }
    summary.cells.push_back(ComputeCell(plan, cell));
  }
  summary.table = RecallTable(summary.cells);
  return summary;
}

}  // namespace vpr
