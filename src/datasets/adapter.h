// The adapter registry (internal to vpr_datasets): one function per ground-truth format, chosen by the
// descriptor's `adapter` key, reading its options from the descriptor's `ground_truth` mapping.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/dataset.h"
#include "datasets/ground_truth_rules.h"

namespace vpr {

// Typed access to an options mapping that remembers which keys were read, so that Finish() can reject
// misspelt keys with a ConfigError naming the key, the place and the accepted keys.
class Options {
 public:
  Options(YAML::Node node, std::string where, fs::path base);
  bool Has(const std::string& key) const;
  std::string Str(const std::string& key, const std::string& def);
  std::optional<std::string> OptStr(const std::string& key);
  double Double(const std::string& key, double def);
  int64_t Int(const std::string& key, int64_t def);
  bool Bool(const std::string& key, bool def);
  // One of `choices`; throws naming the key, the value and the choices.
  std::string Choice(const std::string& key, const std::string& def, const std::vector<std::string>& choices);
  // A path relative to `base` (the dataset root) unless absolute; "${data_root}" is not expanded here
  // (the descriptor loader does it).
  fs::path Path(const std::string& key, const std::string& def);
  std::optional<fs::path> OptPath(const std::string& key);
  YAML::Node Raw(const std::string& key);  // a null node when absent: test with Has()
  void Finish() const;
  const std::string& where() const { return where_; }
  const fs::path& base() const { return base_; }

 private:
  YAML::Node node_;
  std::string where_;
  fs::path base_;
  std::set<std::string> used_;
};

struct AdapterContext {
  std::string dataset;  // descriptor name (for messages)
  fs::path root;        // dataset folder
  fs::path data_root;
  // Why the descriptor's db_images / q_images could not be read (empty when they were, or were not given);
  // adapters that define their own lists ignore it, RequireImages reports it.
  std::string db_list_error, q_list_error;
};

// Fills ds.gt (and, for adapters that define them, ds.db_images / ds.q_images / ds.objects). On entry
// ds.db_images and ds.q_images hold the descriptor's lists (empty when not given or not readable).
using AdapterFn = std::function<void(const AdapterContext&, Options&, Dataset&)>;

struct AdapterInfo {
  std::string name;
  std::string summary;
  AdapterFn fn;
};

const std::vector<AdapterInfo>& AdapterRegistry();
const AdapterInfo& FindAdapter(const std::string& name, std::string_view dataset);

// Shared steps of several adapters.
// Throws when an image list the adapter needs is empty, naming the descriptor key.
void RequireImages(const Dataset& ds, const AdapterContext& c, bool db, bool q);
// Replaces `images` by `keys` (already in their final order). When the descriptor listed images too and
// the two sets differ, warns with the counts and the first difference (`datasets check` details it).
void AdoptImages(std::vector<std::string>& images, std::vector<std::string> keys, const std::string& what);
// Query i <-> database i after natural sort; `check_stems` makes pairs with different stems an error
// (otherwise a warning and a note in the ground truth).
void IndexPairs(const AdapterContext& c, bool check_stems, Dataset& ds);
// Positives within `radius` (RadiusNeighbors), no junk, with the rule's name, unit and source recorded.
GroundTruth RadiusGroundTruth(const Points& db, const Points& q, double radius, std::string rule,
                              std::string unit, std::string source, std::string_view what);

// Registration functions of the adapter files (called once by AdapterRegistry()).
// Positives = database frames i-r..i+r of query frame i (natural order), rule "frame-window".
void SetFrameWindow(Dataset& ds, int64_t r);

void RegisterGenericAdapters(std::vector<AdapterInfo>& r);
void RegisterBaiduAdapter(std::vector<AdapterInfo>& r);
void RegisterPittsAdapter(std::vector<AdapterInfo>& r);
void RegisterMslsAdapter(std::vector<AdapterInfo>& r);
void RegisterPlacesVpairInsideOutAdapters(std::vector<AdapterInfo>& r);
void RegisterRevisitopAdapter(std::vector<AdapterInfo>& r);
void RegisterOoiAdapter(std::vector<AdapterInfo>& r);

}  // namespace vpr
