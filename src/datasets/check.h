// `vprbench datasets list` and `vprbench datasets check NAME`: what of a dataset is on disk, and what is
// missing or inconsistent (counts versus SPEC section 3, images missing from folders and caches, cache
// shapes versus the descriptor's sizes, ground-truth coverage, vocabularies).
#pragma once

#include <string>
#include <vector>

#include "datasets/dataset.h"

namespace vpr {

enum class Severity { kOk, kInfo, kWarning, kError };
std::string SeverityName(Severity s);  // "ok", "info", "warn", "error"

struct CheckIssue {
  Severity severity = Severity::kInfo;
  std::string message;
};

struct CheckOptions {
  std::vector<std::string> backbones;  // empty = every backbone of the descriptor; named ones must be complete
  bool deep = false;                   // check the mask size and feature shape of every image, not only the first
  size_t max_listed = 5;               // names listed per problem
};

struct CheckReport {
  std::string dataset;
  bool loaded = false;
  std::vector<CheckIssue> issues;
  size_t Count(Severity s) const;
  bool ok() const { return loaded && Count(Severity::kError) == 0; }
  std::string Text() const;  // one line per issue, "[error] ..."
};

CheckReport CheckDataset(const YAML::Node& node, const DatasetContext& ctx, const CheckOptions& options = {});
CheckReport CheckLoadedDataset(const Dataset& ds, const DatasetContext& ctx, const CheckOptions& options = {});

// One row of `datasets list`.
struct ProbeResult {
  std::string name, adapter;
  fs::path root;
  bool found = false;      // loaded (images and ground truth readable)
  std::string status;      // "ok", or what is missing
  size_t num_db = 0, num_q = 0;
  std::vector<std::string> backbones_complete;  // backbones whose four cache files exist
};
ProbeResult ProbeDataset(const std::string& name, const DatasetContext& ctx);

}  // namespace vpr
