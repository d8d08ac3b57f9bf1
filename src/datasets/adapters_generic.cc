// The registry, the options helper, and the generic adapters that let a new dataset be described by a YAML
// file alone (docs/adding-a-dataset.md): vg, coordinates, positives, frame-window, index-pairs.
#include <algorithm>
#include <unordered_set>

#include "datasets/adapter.h"
#include "datasets/image_lists.h"
#include "datasets/positives.h"
#include "util/error.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr {

// ---------------------------------------------------------------------------------------------------------
// Options

Options::Options(YAML::Node node, std::string where, fs::path base)
    : node_(node), where_(std::move(where)), base_(std::move(base)) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    ThrowConfig("{}: expected a mapping of options, found a {}", where_, node_.IsSequence() ? "list" : "scalar");
}

bool Options::Has(const std::string& key) const { return node_ && node_.IsMap() && node_[key] && !node_[key].IsNull(); }

YAML::Node Options::Raw(const std::string& key) {
  used_.insert(key);
  if (!Has(key)) return YAML::Node();
  return node_[key];
}

std::optional<std::string> Options::OptStr(const std::string& key) {
  used_.insert(key);
  if (!Has(key)) return std::nullopt;
  const YAML::Node n = node_[key];
  if (!n.IsScalar()) ThrowConfig("{}.{}: expected a scalar value", where_, key);
  return n.as<std::string>();
}

std::string Options::Str(const std::string& key, const std::string& def) { return OptStr(key).value_or(def); }

double Options::Double(const std::string& key, double def) {
  auto s = OptStr(key);
  return s ? ParseDouble(*s, where_ + "." + key) : def;
}

int64_t Options::Int(const std::string& key, int64_t def) {
  auto s = OptStr(key);
  return s ? ParseInt(*s, where_ + "." + key) : def;
}

bool Options::Bool(const std::string& key, bool def) {
  auto s = OptStr(key);
  if (!s) return def;
  const std::string v = ToLower(*s);
  if (v == "true" || v == "yes" || v == "on" || v == "1") return true;
  if (v == "false" || v == "no" || v == "off" || v == "0") return false;
  ThrowConfig("{}.{}: '{}' is not a boolean (true or false)", where_, key, *s);
}

std::string Options::Choice(const std::string& key, const std::string& def, const std::vector<std::string>& choices) {
  const std::string v = Str(key, def);
  if (std::find(choices.begin(), choices.end(), v) == choices.end())
    ThrowConfig("{}.{}: '{}' is not one of {}", where_, key, v, Join(choices, ", "));
  return v;
}

fs::path Options::Path(const std::string& key, const std::string& def) {
  fs::path p = Str(key, def);
  return p.is_absolute() ? p : base_ / p;
}

std::optional<fs::path> Options::OptPath(const std::string& key) {
  auto s = OptStr(key);
  if (!s) return std::nullopt;
  fs::path p = *s;
  return p.is_absolute() ? p : base_ / p;
}

void Options::Finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (!used_.count(k)) {
      std::vector<std::string> known(used_.begin(), used_.end());
      ThrowConfig("{}: unknown option '{}' (this adapter reads: {})", where_, k, known.empty() ? "none" : Join(known, ", "));
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Registry and shared steps

const std::vector<AdapterInfo>& AdapterRegistry() {
  static const std::vector<AdapterInfo> registry = [] {
    std::vector<AdapterInfo> r;
    RegisterGenericAdapters(r);
    RegisterBaiduAdapter(r);
    RegisterPittsAdapter(r);
    RegisterMslsAdapter(r);
    RegisterPlacesVpairInsideOutAdapters(r);
    RegisterRevisitopAdapter(r);
    RegisterOoiAdapter(r);
    return r;
  }();
  return registry;
}

const AdapterInfo& FindAdapter(const std::string& name, std::string_view dataset) {
  for (const auto& a : AdapterRegistry())
    if (a.name == name) return a;
  std::vector<std::string> names;
  for (const auto& a : AdapterRegistry()) names.push_back(a.name);
  ThrowConfig("dataset {}: adapter '{}' is unknown (known adapters: {})", dataset, name, Join(names, ", "));
}

std::vector<std::pair<std::string, std::string>> KnownAdapters() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& a : AdapterRegistry()) out.emplace_back(a.name, a.summary);
  return out;
}

void RequireImages(const Dataset& ds, const AdapterContext& c, bool db, bool q) {
  if (db && ds.db_images.empty() && !c.db_list_error.empty()) throw InputError(c.db_list_error);
  if (q && ds.q_images.empty() && !c.q_list_error.empty()) throw InputError(c.q_list_error);
  if (db && ds.db_images.empty())
    ThrowConfig("dataset {}: adapter '{}' needs the database images (db_images: {} gives none)", c.dataset, ds.adapter,
                ds.db_images_spec.empty() ? "not set" : ds.db_images_spec);
  if (q && ds.q_images.empty())
    ThrowConfig("dataset {}: adapter '{}' needs the query images (q_images: {} gives none)", c.dataset, ds.adapter,
                ds.q_images_spec.empty() ? "not set" : ds.q_images_spec);
}

void AdoptImages(std::vector<std::string>& images, std::vector<std::string> keys, const std::string& what) {
  if (!images.empty()) {
    const std::unordered_set<std::string> listed(images.begin(), images.end());
    size_t missing = 0;
    std::string first;
    for (const auto& k : keys)
      if (!listed.count(k)) {
        if (!missing) first = k;
        ++missing;
      }
    if (missing || listed.size() != keys.size())
      LogWarn("{}: the ground truth names {} images, the descriptor's image list {}; {} ground-truth images are not "
              "in the list{}{}",
              what, keys.size(), listed.size(), missing, missing ? " (first: " + first : "", missing ? ")" : "");
  }
  images = std::move(keys);
}

GroundTruth RadiusGroundTruth(const Points& db, const Points& q, double radius, std::string rule, std::string unit,
                              std::string source, std::string_view what) {
  GroundTruth gt;
  gt.positives = RadiusNeighbors(db, q, radius, what);
  gt.junk.assign(gt.positives.size(), {});
  gt.rule = std::move(rule);
  gt.radius = radius;
  gt.radius_unit = std::move(unit);
  gt.source = std::move(source);
  return gt;
}

// ---------------------------------------------------------------------------------------------------------
// Generic adapters

namespace {

void VgAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const double radius = o.Double("radius", 25.0);
  o.Finish();
  RequireImages(ds, c, true, true);
  const std::string w = "dataset " + c.dataset;
  const Points db = VgUtmPoints(ds.db_images, w + " database");  // database errors first
  const Points q = VgUtmPoints(ds.q_images, w + " queries");
  ds.gt = RadiusGroundTruth(db, q, radius, "utm-radius", "m", "VG file names (@easting@northing@...)", w);
}

void CoordinatesAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  CoordColumns cols;
  cols.name = o.Str("name_column", "name");
  cols.x = o.Str("x_column", "x");
  cols.y = o.Str("y_column", "y");
  cols.z = o.Str("z_column", "z");
  const std::string dims = o.Choice("dims", "auto", {"auto", "2", "3"});
  cols.dims = dims == "auto" ? 0 : std::stoi(dims);
  if (!o.Has("radius")) ThrowConfig("dataset {}: ground_truth.radius is required by the coordinates adapter", c.dataset);
  const double radius = o.Double("radius", 0.0);
  const auto file = o.OptPath("file");
  const auto db_file = o.OptPath("db_file");
  const auto q_file = o.OptPath("q_file");
  o.Finish();
  RequireImages(ds, c, true, true);
  if (file && (db_file || q_file))
    ThrowConfig("dataset {}: give either ground_truth.file or db_file + q_file, not both", c.dataset);
  if (!file && !(db_file && q_file))
    ThrowConfig("dataset {}: the coordinates adapter needs ground_truth.file or both db_file and q_file", c.dataset);
  Points db, q;
  std::string source;
  if (file) {
    // One table for both sides: a name in both lists would be ambiguous.
    const NameIndex qi(ds.q_images);
    for (const auto& d : ds.db_images)
      if (qi.Find(d) >= 0)
        ThrowConfig("dataset {}: image '{}' is both a database and a query image; use db_file and q_file", c.dataset, d);
    const CsvTable t = ReadCsv(*file);
    db = CoordinatesFromCsv(t, ds.db_images, cols, "database");
    q = CoordinatesFromCsv(t, ds.q_images, cols, "query");
    source = file->string();
  } else {
    db = CoordinatesFromCsv(ReadCsv(*db_file), ds.db_images, cols, "database");
    q = CoordinatesFromCsv(ReadCsv(*q_file), ds.q_images, cols, "query");
    source = db_file->string() + ", " + q_file->string();
  }
  if (db.dim != q.dim)
    ThrowInput("dataset {}: database coordinates are {}-D but query coordinates {}-D", c.dataset, db.dim, q.dim);
  ds.gt = RadiusGroundTruth(db, q, radius, db.dim == 3 ? "coordinates-3d-radius" : "coordinates-radius",
                            o.Str("unit", "m"), source, "dataset " + c.dataset);
}

void PositivesAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const fs::path file = o.Path("file", "");
  if (!o.Has("file")) ThrowConfig("dataset {}: ground_truth.file is required by the positives adapter", c.dataset);
  const std::string format = o.Choice("format", "auto", {"auto", "npy", "pkl", "csv", "txt"});
  const PositivesLayout layout = ParsePositivesLayout(o.Str("layout", "auto"));
  const int64_t base = o.Int("base", 0);
  const auto junk_file = o.OptPath("junk_file");
  o.Finish();
  RequireImages(ds, c, true, true);
  ds.gt = GroundTruth();
  ds.gt.positives = ReadPositivesFile(file, format, layout, base, ds, "dataset " + c.dataset + " positives");
  ds.gt.junk = junk_file ? ReadPositivesFile(*junk_file, format, layout, base, ds, "dataset " + c.dataset + " junk")
                         : std::vector<std::vector<int64_t>>(ds.q_images.size());
  ds.gt.rule = "positives-list";
  ds.gt.source = file.string() + (junk_file ? ", junk " + junk_file->string() : "");
}

void FrameWindowAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  if (!o.Has("window")) ThrowConfig("dataset {}: ground_truth.window (frames) is required by frame-window", c.dataset);
  const int64_t r = o.Int("window", 0);
  o.Finish();
  RequireImages(ds, c, true, true);
  SetFrameWindow(ds, r);
}

}  // namespace

// Query i <-> database i after natural sort (AmsterTime; pairs share their stem).
void IndexPairs(const AdapterContext& c, bool check_stems, Dataset& ds) {
  RequireImages(ds, c, true, true);
  if (ds.db_images.size() != ds.q_images.size())
    ThrowInput("dataset {}: index pairs need as many database as query images, found {} and {}", c.dataset,
               ds.db_images.size(), ds.q_images.size());
  size_t mismatched = 0;
  std::string first;
  for (size_t i = 0; i < ds.q_images.size(); ++i)
    if (Stem(ds.q_images[i]) != Stem(ds.db_images[i])) {
      if (!mismatched) first = fmt::format("query {} '{}' vs database '{}'", i, ds.q_images[i], ds.db_images[i]);
      ++mismatched;
    }
  if (mismatched && check_stems)
    ThrowInput("dataset {}: {} index pairs do not share their stem (first: {})", c.dataset, mismatched, first);
  if (mismatched) LogWarn("dataset {}: {} index pairs do not share their stem (first: {})", c.dataset, mismatched, first);
  ds.gt = GroundTruth();
  ds.gt.positives.resize(ds.q_images.size());
  for (size_t i = 0; i < ds.q_images.size(); ++i) ds.gt.positives[i] = {static_cast<int64_t>(i)};
  ds.gt.junk.assign(ds.q_images.size(), {});
  ds.gt.rule = "index-pairs";
  ds.gt.source = "natural order of the image names";
  if (mismatched) ds.gt.notes = fmt::format("{} pairs with different stems", mismatched);
}

namespace {
void IndexPairsAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const bool check = o.Bool("check_stems", false);
  o.Finish();
  IndexPairs(c, check, ds);
}
}  // namespace

void RegisterGenericAdapters(std::vector<AdapterInfo>& r) {
  r.push_back({"vg", "UTM easting/northing from VG file names (@e@n@...), positives within `radius` m (default 25)",
               VgAdapter});
  r.push_back({"coordinates",
               "csv with name, x, y[, z] (`file`, or `db_file` + `q_file`), positives within `radius`",
               CoordinatesAdapter});
  r.push_back({"positives", "explicit positives per query from npy / pkl / csv / txt (`file`, `layout`, `base`)",
               PositivesAdapter});
  r.push_back({"frame-window", "positives = database frames i-r..i+r (`window` = r)", FrameWindowAdapter});
  r.push_back({"index-pairs", "query i <-> database i in natural order (`check_stems`)", IndexPairsAdapter});
  r.push_back({"amstertime", "AmsterTime: old/ query i <-> new/ database i in natural order (`check_stems`)",
               IndexPairsAdapter});
}

void SetFrameWindow(Dataset& ds, int64_t r) {
  ds.gt = GroundTruth();
  ds.gt.positives = FrameWindow(ds.q_images.size(), ds.db_images.size(), r);
  ds.gt.junk.assign(ds.q_images.size(), {});
  ds.gt.rule = "frame-window";
  ds.gt.radius = static_cast<double>(r);
  ds.gt.radius_unit = "frames";
  ds.gt.source = "natural order of the image names";
}

}  // namespace vpr
