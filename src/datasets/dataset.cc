// Descriptor loading (docs/dataset-yaml.md): resolve names / files / `extends`, parse the common keys, read
// the image lists, run the adapter, validate what it produced.
#include "datasets/dataset.h"

#include <algorithm>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#include "datasets/adapter.h"
#include "datasets/image_lists.h"
#include "io/caches.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr {

// ---------------------------------------------------------------------------------------------------------
// Small types

size_t GroundTruth::num_with_positives() const {
  return static_cast<size_t>(
      std::count_if(positives.begin(), positives.end(), [](const auto& p) { return !p.empty(); }));
}

bool GroundTruth::has_junk() const {
  return std::any_of(junk.begin(), junk.end(), [](const auto& j) { return !j.empty(); });
}

std::string GroundTruth::Describe() const {
  std::string r = rule.empty() ? "?" : rule;
  if (radius_unit == "m" || radius_unit == "frames") r += fmt::format(" {:g} {}", radius, radius_unit);
  if (!protocol.empty()) r += " (" + protocol + ")";
  r += fmt::format(", {} queries ({} with positives{})", num_queries(), num_with_positives(),
                   has_junk() ? ", with junk" : "");
  r += ", queries without positives: " + queries_without_positives;
  if (!notes.empty()) r += "; " + notes;
  return r;
}

int64_t OoiObject::area() const { return std::count(mask.begin(), mask.end(), uint8_t{1}); }

const Dataset& WithMaskSize(const Dataset& ds, const std::string& backbone, std::optional<Dataset>* storage) {
  const CacheFiles& c = ds.Caches(backbone);
  if (c.sam_width == 0 || (c.sam_width == ds.sam_width && c.sam_height == ds.sam_height)) return ds;
  if (!ds.objects.empty())
    ThrowConfig("dataset {}: backbone '{}' has masks at {}x{}, but the object annotations are rasterised at the "
                "dataset's sam_size {}x{}", ds.name, backbone, c.sam_width, c.sam_height, ds.sam_width, ds.sam_height);
  storage->emplace(ds);
  (*storage)->sam_width = c.sam_width;
  (*storage)->sam_height = c.sam_height;
  return **storage;
}

const CacheFiles& Dataset::Caches(const std::string& backbone) const {
  auto it = caches.find(backbone);
  if (it != caches.end()) return it->second;
  std::vector<std::string> known;
  for (const auto& [k, v] : caches) known.push_back(k);
  ThrowConfig("dataset {}: no caches for backbone '{}' (known: {})", name, backbone,
              known.empty() ? "none" : Join(known, ", "));
}

// ---------------------------------------------------------------------------------------------------------
// Context

fs::path DefaultDescriptorsDir() {
#ifdef VPRBENCH_SOURCE_DIR
  return fs::path(VPRBENCH_SOURCE_DIR) / "datasets";
#else
  return fs::path("datasets");
#endif
}

DatasetContext MakeDatasetContext(const std::string& data_root, const std::string& datasets_dir,
                                  const std::string& vocab_root) {
  auto env = [](const char* n) -> std::string {
    const char* v = std::getenv(n);
    return v ? v : "";
  };
  DatasetContext c;
  c.data_root = !data_root.empty() ? data_root : env("VPRBENCH_DATA");
  c.vocab_root = !vocab_root.empty() ? vocab_root : env("VPRBENCH_VOCAB_ROOT");
  const std::string d = !datasets_dir.empty() ? datasets_dir : env("VPRBENCH_DATASETS");
  c.descriptors_dir = !d.empty() ? fs::path(d) : DefaultDescriptorsDir();
  return c;
}

// ---------------------------------------------------------------------------------------------------------
// Descriptor resolution

namespace {

constexpr int kMaxExtends = 8;

YAML::Node LoadYaml(const fs::path& file) {
  if (!PathExists(file)) ThrowConfig("dataset descriptor {} does not exist", file.string());
  try {
    YAML::Node n = YAML::Load(ReadFile(file));
    if (!n.IsMap()) ThrowConfig("dataset descriptor {}: expected a mapping at the top level", file.string());
    return n;
  } catch (const YAML::Exception& e) {
    ThrowConfig("dataset descriptor {}: {}", file.string(), e.what());
  }
}

std::vector<fs::path> DescriptorFiles(const DatasetContext& ctx) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (ctx.descriptors_dir.empty() || !fs::is_directory(ctx.descriptors_dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(ctx.descriptors_dir)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".yaml" || ext == ".yml")) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The descriptor file of a dataset name or alias (case-insensitive), or empty.
fs::path FindDescriptor(const std::string& name, const DatasetContext& ctx) {
  const std::string want = ToLower(name);
  for (const auto& f : DescriptorFiles(ctx))
    if (ToLower(f.stem().string()) == want) return f;
  for (const auto& f : DescriptorFiles(ctx)) {
    YAML::Node n;
    try {
      n = YAML::Load(ReadFile(f));
    } catch (const YAML::Exception&) {
      continue;
    }
    if (!n.IsMap()) continue;
    if (n["name"] && ToLower(n["name"].as<std::string>()) == want) return f;
    if (n["aliases"] && n["aliases"].IsSequence())
      for (const auto& a : n["aliases"])
        if (ToLower(a.as<std::string>()) == want) return f;
  }
  return {};
}

bool LooksLikePath(const std::string& s) {
  return s.find('/') != std::string::npos || EndsWith(s, ".yaml") || EndsWith(s, ".yml");
}

// `over` merged onto a copy of `base`: mappings recursively, anything else replaced; a null value removes
// the key (so an override can drop e.g. an image list the adapter should define).
YAML::Node Merge(const YAML::Node& base, const YAML::Node& over) {
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string k = kv.first.as<std::string>();
    if (kv.second.IsNull()) {
      out.remove(k);
    } else if (kv.second.IsMap() && out[k] && out[k].IsMap()) {
      out[k] = Merge(out[k], kv.second);
    } else {
      out[k] = YAML::Clone(kv.second);
    }
  }
  return out;
}

YAML::Node Resolve(const YAML::Node& node, const DatasetContext& ctx, const fs::path& base_dir, fs::path* file,
                   int depth);

YAML::Node ResolveMapping(const YAML::Node& m, const DatasetContext& ctx, const fs::path& base_dir, fs::path* file,
                          int depth) {
  std::string ref;
  if (m["extends"]) {
    if (!m["extends"].IsScalar()) ThrowConfig("dataset descriptor: `extends` must be a dataset name or a file path");
    ref = m["extends"].as<std::string>();
  } else if (!m["adapter"] && m["name"] && m["name"].IsScalar() &&
             !FindDescriptor(m["name"].as<std::string>(), ctx).empty()) {
    // {name: KNOWN, ...overrides} without an adapter of its own refines the known descriptor.
    ref = m["name"].as<std::string>();
  }
  if (ref.empty()) return YAML::Clone(m);
  fs::path base_file;
  if (LooksLikePath(ref) && fs::path(ref).is_relative() && !base_dir.empty()) ref = (base_dir / ref).string();
  const YAML::Node base = Resolve(YAML::Node(ref), ctx, base_dir, &base_file, depth + 1);
  YAML::Node over = YAML::Clone(m);
  over.remove("extends");
  if (file && file->empty()) *file = base_file;
  return Merge(base, over);
}

YAML::Node Resolve(const YAML::Node& node, const DatasetContext& ctx, const fs::path& base_dir, fs::path* file,
                   int depth) {
  if (depth > kMaxExtends) ThrowConfig("dataset descriptor: `extends` nested deeper than {} (a cycle?)", kMaxExtends);
  if (!node || node.IsNull()) ThrowConfig("dataset: empty dataset reference (give a name, a file or a mapping)");
  if (node.IsScalar()) {
    const std::string s = node.as<std::string>();
    fs::path f;
    if (LooksLikePath(s)) {
      f = s;
    } else {
      f = FindDescriptor(s, ctx);
      if (f.empty()) {
        std::vector<std::string> names;
        try {
          names = KnownDatasets(ctx);
        } catch (const Error&) {
        }
        ThrowConfig("dataset '{}' is unknown: no descriptor in {} has this name or alias (known: {})", s,
                    ctx.descriptors_dir.string(), names.empty() ? "none" : Join(names, ", "));
      }
    }
    if (file) *file = f;
    const YAML::Node loaded = LoadYaml(f);
    fs::path dummy;
    return ResolveMapping(loaded, ctx, f.parent_path(), &dummy, depth);
  }
  if (node.IsMap()) {
    if (file) file->clear();
    fs::path from_base;
    YAML::Node r = ResolveMapping(node, ctx, base_dir, &from_base, depth);
    if (file) *file = from_base;  // an inline refinement records the descriptor it refines
    return r;
  }
  ThrowConfig("dataset: expected a name, a descriptor path or a mapping, found a list");
}

// "${data_root}" in any string value becomes the data root.
void ExpandVariables(YAML::Node n, const fs::path& data_root, const std::string& key = "") {
  if (n.IsMap()) {
    for (auto kv : n) ExpandVariables(kv.second, data_root, kv.first.as<std::string>());
  } else if (n.IsSequence()) {
    for (auto e : n) ExpandVariables(e, data_root, key);
  } else if (n.IsScalar()) {
    std::string s = n.Scalar();
    const std::string tag = "${data_root}";
    if (s.find(tag) == std::string::npos) return;
    if (data_root.empty())
      ThrowConfig("dataset descriptor: `{}: {}` uses ${{data_root}} but no data root is set (use --data-root or "
                  "$VPRBENCH_DATA)", key, s);
    for (size_t p = s.find(tag); p != std::string::npos; p = s.find(tag)) s.replace(p, tag.size(), data_root.string());
    n = s;
  }
}

// ---------------------------------------------------------------------------------------------------------
// Parsing

std::string ScalarOr(const YAML::Node& d, const char* key, const std::string& def, const std::string& where) {
  if (!d[key] || d[key].IsNull()) return def;
  if (!d[key].IsScalar()) ThrowConfig("{}: `{}` must be a scalar", where, key);
  return d[key].as<std::string>();
}

std::array<int, 2> SizeOr(const YAML::Node& d, const char* key, std::array<int, 2> def, const std::string& where) {
  if (!d[key] || d[key].IsNull()) return def;
  const YAML::Node n = d[key];
  if (!n.IsSequence() || n.size() != 2) ThrowConfig("{}: `{}` must be [width, height]", where, key);
  std::array<int, 2> v{};
  for (int i = 0; i < 2; ++i) v[i] = static_cast<int>(ParseInt(n[i].as<std::string>(), where + "." + key));
  if (v[0] <= 0 || v[1] <= 0) ThrowConfig("{}: `{}` [{}, {}] must be positive", where, key, v[0], v[1]);
  return v;
}

fs::path Under(const fs::path& root, const std::string& p) {
  const fs::path x = p;
  return x.is_absolute() ? x : root / x;
}

bool IsListFile(const std::string& spec) {
  const std::string l = ToLower(spec);
  return EndsWith(l, ".txt") || EndsWith(l, ".npy") || EndsWith(l, ".lst") || EndsWith(l, ".list");
}

const char* kBackboneG = "dinov2_vitg14";
const char* kBackboneNV = "dinov2_vitb14_nv";

void ParseCaches(const YAML::Node& d, Dataset& ds, const std::string& where) {
  const std::string prefix = ScalarOr(d, "cache_prefix", ds.name, where);
  const fs::path dir = Under(ds.root, ScalarOr(d, "caches_dir", "out", where));
  const std::string sw = std::to_string(ds.sam_width), w = std::to_string(ds.image_width);
  CacheFiles g;
  g.db_masks = dir / (prefix + "_r_masks_" + sw + ".h5");
  g.q_masks = dir / (prefix + "_q_masks_" + sw + ".h5");
  g.db_features = dir / (prefix + "_r_dino_" + w + ".h5");
  g.q_features = dir / (prefix + "_q_dino_" + w + ".h5");
  g.pca_domain = dir / (prefix + "_r_fitted_pca_model_order3.pkl");
  g.pca_map = dir / (prefix + "_r_fitted_pca_model_order3_map.pkl");
  std::map<std::string, CacheFiles> out;
  auto apply = [&](CacheFiles& c, const YAML::Node& n, const std::string& b) {
    const std::string wb = where + ".caches." + b;
    if (!n.IsMap()) ThrowConfig("{}: expected a mapping of cache files", wb);
    static const std::set<std::string> keys = {"db_masks", "q_masks",  "db_features", "q_features",
                                               "features_dataset", "pca_domain", "pca_map", "sam_size"};
    for (const auto& kv : n) {
      const std::string k = kv.first.as<std::string>();
      if (!keys.count(k))
        ThrowConfig("{}: unknown key '{}' (expected db_masks, q_masks, db_features, q_features, features_dataset, "
                    "pca_domain, pca_map, sam_size)", wb, k);
      if (k == "sam_size") {
        const auto sam = SizeOr(n, "sam_size", {0, 0}, wb);  // [W, H], both positive
        c.sam_width = sam[0];
        c.sam_height = sam[1];
        continue;
      }
      const std::string v = kv.second.as<std::string>();
      if (k == "db_masks") c.db_masks = Under(ds.root, v);
      if (k == "q_masks") c.q_masks = Under(ds.root, v);
      if (k == "db_features") c.db_features = Under(ds.root, v);
      if (k == "q_features") c.q_features = Under(ds.root, v);
      if (k == "features_dataset") c.features_dataset = v;
      if (k == "pca_domain") c.pca_domain = Under(ds.root, v);
      if (k == "pca_map") c.pca_map = Under(ds.root, v);
    }
  };
  const YAML::Node caches = d["caches"];
  if (caches && !caches.IsNull() && !caches.IsMap()) ThrowConfig("{}: `caches` must be a mapping by backbone", where);
  if (caches && caches[kBackboneG]) {
    if (caches[kBackboneG].IsNull()) {
      g = CacheFiles();
    } else {
      apply(g, caches[kBackboneG], kBackboneG);
    }
  }
  const bool drop_g = caches && caches[kBackboneG] && caches[kBackboneG].IsNull();
  if (!drop_g) out[kBackboneG] = g;
  // The fine-tuned backbone shares the SAM masks and has its own `_dinoNV_` features and PCA pickles.
  CacheFiles nv = g;
  if (drop_g) {
    nv.db_masks = dir / (prefix + "_r_masks_" + sw + ".h5");
    nv.q_masks = dir / (prefix + "_q_masks_" + sw + ".h5");
  }
  nv.db_features = dir / (prefix + "_r_dinoNV_" + w + ".h5");
  nv.q_features = dir / (prefix + "_q_dinoNV_" + w + ".h5");
  nv.pca_domain = dir / (prefix + "_r_fitted_pca_model_order3_dinoNV.pkl");
  nv.pca_map = dir / (prefix + "_r_fitted_pca_model_order3_map_dinoNV.pkl");
  const bool drop_nv = caches && caches[kBackboneNV] && caches[kBackboneNV].IsNull();
  if (caches && caches[kBackboneNV] && !drop_nv) apply(nv, caches[kBackboneNV], kBackboneNV);
  if (!drop_nv) out[kBackboneNV] = nv;
  if (caches && caches.IsMap())
    for (const auto& kv : caches) {
      const std::string b = kv.first.as<std::string>();
      if (b == kBackboneG || b == kBackboneNV || kv.second.IsNull()) continue;
      // Other backbones (e.g. RADIOv2 or FastSAM caches of supplementary tables 10 and 12) name every file.
      CacheFiles c;
      apply(c, kv.second, b);
      if (c.db_masks.empty() || c.q_masks.empty() || c.db_features.empty() || c.q_features.empty())
        ThrowConfig("{}.caches.{}: a backbone other than {} and {} must name db_masks, q_masks, db_features and "
                    "q_features", where, b, kBackboneG, kBackboneNV);
      out[b] = c;
    }
  ds.caches = std::move(out);
}

// Reads an image list spec into keys; failures are returned as a message (adapters that define their own
// lists do not need the descriptor's).
std::vector<std::string> ReadImageSpec(const std::string& spec, const Dataset& ds, bool db, fs::path* dir,
                                       std::string* error) {
  const std::string what = fmt::format("dataset {} {}", ds.name, db ? "db_images" : "q_images");
  try {
    if (spec == "cache") {
      const auto it = ds.caches.count(kBackboneG) ? ds.caches.find(kBackboneG) : ds.caches.begin();
      if (it == ds.caches.end()) ThrowConfig("{}: `cache` needs a caches entry", what);
      const fs::path masks = db ? it->second.db_masks : it->second.q_masks;
      if (!PathExists(masks)) ThrowInput("{}: masks cache {} does not exist", what, masks.string());
      return MaskCache(masks).ImageNames();
    }
    const fs::path p = Under(ds.root, spec);
    if (IsListFile(spec)) return KeysOf(ReadNameList(p, what), what + " (" + p.string() + ")");
    *dir = p;
    return ListImageFolder(p, what);
  } catch (const InputError& e) {
    *error = e.what();
    return {};
  }
}

Dataset Parse(const YAML::Node& d, const fs::path& file, const DatasetContext& ctx) {
  const std::string where = file.empty() ? "inline dataset descriptor" : "dataset descriptor " + file.string();
  static const std::set<std::string> known = {
      "name",     "aliases",      "description", "adapter",     "root",       "db_images",
      "q_images", "db_dir",       "q_dir",       "image_size",  "sam_size",   "vocabulary",
      "caches",   "cache_prefix", "caches_dir",  "ground_truth", "queries_without_positives",
      "evaluation", "expected_counts"};
  for (const auto& kv : d) {
    const std::string k = kv.first.as<std::string>();
    if (!known.count(k))
      ThrowConfig("{}: unknown key '{}' (keys: {})", where, k, Join(std::vector<std::string>(known.begin(), known.end()), ", "));
  }
  Dataset ds;
  ds.name = ScalarOr(d, "name", "", where);
  if (ds.name.empty()) ThrowConfig("{}: `name` is required", where);
  const std::string w = "dataset " + ds.name;
  ds.descriptor = file;
  ds.resolved = YAML::Clone(d);
  ds.description = ScalarOr(d, "description", "", where);
  ds.adapter = ScalarOr(d, "adapter", "", where);
  if (ds.adapter.empty()) ThrowConfig("{}: `adapter` is required", w);
  const AdapterInfo& adapter = FindAdapter(ds.adapter, ds.name);

  const fs::path root = ScalarOr(d, "root", ds.name, where);
  if (root.is_absolute()) {
    ds.root = root;
  } else {
    if (ctx.data_root.empty())
      ThrowConfig("{}: root '{}' is relative and no data root is set (use --data-root or $VPRBENCH_DATA)", w,
                  root.string());
    ds.root = ctx.data_root / root;
  }

  const auto img = SizeOr(d, "image_size", {640, 480}, w);
  ds.image_width = img[0];
  ds.image_height = img[1];
  // SAM runs at half the DINO input size (SPEC 1.1), int(0.5 * W), except where the descriptor says so.
  const auto sam = SizeOr(d, "sam_size", {img[0] / 2, img[1] / 2}, w);
  ds.sam_width = sam[0];
  ds.sam_height = sam[1];

  if (const YAML::Node v = d["vocabulary"]; v && !v.IsNull()) {
    if (!v.IsMap()) ThrowConfig("{}: `vocabulary` must be a mapping {{domain: NAME, map: NAME}}", w);
    for (const auto& kv : v) {
      const std::string k = kv.first.as<std::string>();
      if (k != "domain" && k != "map") ThrowConfig("{}.vocabulary: unknown key '{}' (domain, map)", w, k);
    }
    auto voc = [&](const char* k) -> std::string {
      const std::string s = v[k] && !v[k].IsNull() ? v[k].as<std::string>() : "";
      if (s.find('/') != std::string::npos || EndsWith(s, ".pt")) return Under(ds.root, s).string();
      return s;
    };
    ds.domain_vocabulary = voc("domain");
    ds.map_vocabulary = voc("map");
  }
  ParseCaches(d, ds, w);

  ds.queries_without_positives = ScalarOr(d, "queries_without_positives", "skip", where);
  if (ds.queries_without_positives != "skip" && ds.queries_without_positives != "all")
    ThrowConfig("{}: queries_without_positives '{}' must be skip or all", w, ds.queries_without_positives);
  ds.evaluation = ScalarOr(d, "evaluation", "recall", where);
  if (ds.evaluation != "recall" && ds.evaluation != "revisitop")
    ThrowConfig("{}: evaluation '{}' must be recall or revisitop", w, ds.evaluation);
  if (const YAML::Node e = d["expected_counts"]; e && !e.IsNull()) {
    if (!e.IsMap()) ThrowConfig("{}: expected_counts must be {{db: N, query: N}}", w);
    for (const auto& kv : e) {
      const std::string k = kv.first.as<std::string>();
      const int64_t n = ParseInt(kv.second.as<std::string>(), w + ".expected_counts." + k);
      if (k == "db")
        ds.expected_db = n;
      else if (k == "query")
        ds.expected_queries = n;
      else
        ThrowConfig("{}.expected_counts: unknown key '{}' (db, query)", w, k);
    }
  }

  AdapterContext ac;
  ac.dataset = ds.name;
  ac.root = ds.root;
  ac.data_root = ctx.data_root;
  ds.db_images_spec = ScalarOr(d, "db_images", "", where);
  ds.q_images_spec = ScalarOr(d, "q_images", "", where);
  if (!ds.db_images_spec.empty()) ds.db_images = ReadImageSpec(ds.db_images_spec, ds, true, &ds.db_dir, &ac.db_list_error);
  if (!ds.q_images_spec.empty()) ds.q_images = ReadImageSpec(ds.q_images_spec, ds, false, &ds.q_dir, &ac.q_list_error);
  if (const std::string s = ScalarOr(d, "db_dir", "", where); !s.empty()) ds.db_dir = Under(ds.root, s);
  if (const std::string s = ScalarOr(d, "q_dir", "", where); !s.empty()) ds.q_dir = Under(ds.root, s);

  Options opts(d["ground_truth"], w + ": ground_truth", ds.root);
  adapter.fn(ac, opts, ds);

  // What every adapter must deliver.
  if (ds.db_images.empty()) {
    if (!ac.db_list_error.empty()) throw InputError(ac.db_list_error);
    ThrowInput("{}: no database images", w);
  }
  if (ds.q_images.empty()) {
    if (!ac.q_list_error.empty()) throw InputError(ac.q_list_error);
    ThrowInput("{}: no query images", w);
  }
  if (ds.gt.positives.size() != ds.q_images.size())
    Throw("{}: adapter '{}' produced {} ground-truth rows for {} queries", w, ds.adapter, ds.gt.positives.size(),
          ds.q_images.size());
  if (ds.gt.junk.empty()) ds.gt.junk.assign(ds.q_images.size(), {});
  if (ds.gt.junk.size() != ds.q_images.size())
    Throw("{}: adapter '{}' produced {} junk rows for {} queries", w, ds.adapter, ds.gt.junk.size(), ds.q_images.size());
  SortAndCheck(ds.gt.positives, ds.db_images.size(), w + " positives");
  SortAndCheck(ds.gt.junk, ds.db_images.size(), w + " junk");
  if (!ds.objects.empty() && ds.objects.size() != ds.q_images.size())
    Throw("{}: {} objects for {} queries", w, ds.objects.size(), ds.q_images.size());
  ds.gt.queries_without_positives = ds.queries_without_positives;
  LogDebug("{}: {} database, {} query images; {}", w, ds.db_images.size(), ds.q_images.size(), ds.gt.Describe());
  return ds;
}

}  // namespace

YAML::Node ResolveDescriptor(const YAML::Node& node, const DatasetContext& ctx, fs::path* file) {
  fs::path f;
  YAML::Node d = Resolve(node, ctx, fs::current_path(), &f, 0);
  ExpandVariables(d, ctx.data_root);
  if (file) *file = f;
  return d;
}

Dataset LoadDataset(const YAML::Node& node, const DatasetContext& ctx) {
  fs::path file;
  try {
    const YAML::Node d = ResolveDescriptor(node, ctx, &file);
    // An inline mapping that refines a file keeps that file as its descriptor (for the record), but the
    // mapping's own keys apply.
    return Parse(d, file, ctx);
  } catch (const YAML::Exception& e) {
    // A value of the wrong type or form (e.g. a list where a string belongs), found by a yaml-cpp conversion.
    const std::string where = !file.empty() ? file.string() : node.IsScalar() ? node.Scalar() : "(inline mapping)";
    if (e.mark.is_null()) ThrowConfig("dataset descriptor {}: {} (a value of the wrong type or form)", where, e.msg);
    ThrowConfig("dataset descriptor {}: line {}, column {}: {} (a value of the wrong type or form)", where,
                e.mark.line + 1, e.mark.column + 1, e.msg);
  }
}

Dataset LoadDatasetFile(const fs::path& yaml_path, const DatasetContext& ctx) {
  return LoadDataset(YAML::Node(yaml_path.string()), ctx);
}

std::vector<std::string> KnownDatasets(const DatasetContext& ctx) {
  std::vector<std::string> names;
  for (const auto& f : DescriptorFiles(ctx)) {
    try {
      const YAML::Node n = YAML::Load(ReadFile(f));
      names.push_back(n.IsMap() && n["name"] ? n["name"].as<std::string>() : f.stem().string());
    } catch (const YAML::Exception& e) {
      LogWarn("dataset descriptor {} cannot be parsed: {}", f.string(), e.what());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

fs::path ResolveVocabulary(const Dataset& ds, const std::string& which, const std::string& backbone,
                           const DatasetContext& ctx) {
  std::string v = which;
  if (which == "domain") v = ds.domain_vocabulary;
  if (which == "map") v = ds.map_vocabulary;
  if (v.empty())
    ThrowConfig("dataset {}: no {} vocabulary (set vocabulary.{} in {})", ds.name, which, which,
                ds.descriptor.empty() ? "the descriptor" : ds.descriptor.string());
  if (v.find('/') != std::string::npos || EndsWith(v, ".pt")) return v;
  fs::path root = ctx.vocab_root;
  if (root.empty()) {
    if (ctx.data_root.empty())
      ThrowConfig("vocabulary '{}': no vocabulary root (set --vocab-root, $VPRBENCH_VOCAB_ROOT or the data root)", v);
    root = ctx.data_root / "cache" / "vocabulary" / "dinov2_vitg14" / "l31_value_c32";
  }
  // The SegVLAD release stores the fine-tuned backbone's vocabularies as NAMENVFinetuned.
  const bool nv = backbone == kBackboneNV || EndsWith(backbone, "_nv");
  return root / (nv ? v + "NVFinetuned" : v) / "c_centers.pt";
}

nlohmann::json DatasetSummary(const Dataset& ds) {
  nlohmann::json j;
  j["name"] = ds.name;
  j["adapter"] = ds.adapter;
  j["descriptor"] = ds.descriptor.string();
  j["root"] = ds.root.string();
  j["num_db"] = ds.db_images.size();
  j["num_queries"] = ds.q_images.size();
  j["num_queries_with_positives"] = ds.gt.num_with_positives();
  j["positive_rule"] = ds.gt.rule;
  j["radius"] = ds.gt.radius;
  j["radius_unit"] = ds.gt.radius_unit;
  j["ground_truth_source"] = ds.gt.source;
  j["queries_without_positives"] = ds.gt.queries_without_positives;
  j["evaluation"] = ds.evaluation;
  if (!ds.gt.protocol.empty()) j["protocol"] = ds.gt.protocol;
  j["has_junk"] = ds.gt.has_junk();
  if (!ds.gt.notes.empty()) j["notes"] = ds.gt.notes;
  j["image_size"] = {ds.image_width, ds.image_height};
  j["sam_size"] = {ds.sam_width, ds.sam_height};
  if (!ds.objects.empty()) j["num_objects"] = ds.objects.size();
  return j;
}

}  // namespace vpr
