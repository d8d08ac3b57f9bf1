// MSLS val, Copenhagen and San Francisco (SPEC section 3).
// source: npy (default, the SegVLAD code's way): msls_val_{dbImages,qImages,qIdx,pIdx}.npy (the GSV-Cities /
//   SALAD hard-coded ground truth). Queries = qImages[qIdx] with positives pIdx; every image goes to the
//   first city in `cities` whose name is a substring of its path ('cph' is tested before 'sf', as in the
//   code); positives in another city are dropped; both lists are natural-sorted (full paths) and the
//   indices re-mapped; cache keys are the file names.
// source: csv: the official layout, train_val/{city}/{database,query}/postprocessed.csv with `key`,
//   `easting`, `northing`; positives within `radius` (25 m). Images: the descriptor's lists, else the
//   table's keys + `extension` in natural order.
#include <algorithm>

#include "datasets/adapter.h"
#include "datasets/csv.h"
#include "datasets/image_lists.h"
#include "datasets/positives.h"
#include "datasets/py_values.h"
#include "io/npy.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/natsort.h"
#include "util/strings.h"

namespace vpr {
namespace {

std::string CityOf(const std::string& path, const std::vector<std::string>& cities) {
  for (const auto& c : cities)
    if (path.find(c) != std::string::npos) return c;
  return "";
}

std::string ReplaceCity(std::string s, const std::string& city) {
  const std::string tag = "{city}";
  for (size_t p = s.find(tag); p != std::string::npos; p = s.find(tag)) s.replace(p, tag.size(), city);
  return s;
}

struct MslsOptions {
  std::string city;
  std::vector<std::string> cities;
  fs::path db_npy, q_npy, qidx_npy, pidx_npy;  // source npy
  fs::path db_csv, q_csv;                       // source csv
  CoordColumns cols;
  std::string extension;
  double radius = 25.0;
};

void MslsNpy(const AdapterContext& c, const MslsOptions& o, Dataset& ds) {
  const std::string& city = o.city;
  const fs::path &db_f = o.db_npy, &q_f = o.q_npy, &qi_f = o.qidx_npy, &p_f = o.pidx_npy;
  const std::string w = "dataset " + c.dataset;
  for (const auto& f : {db_f, q_f, qi_f, p_f})
    if (!PathExists(f)) ThrowInput("{}: MSLS ground-truth file {} does not exist", w, f.string());
  const std::vector<std::string> db_all = LoadNpy(db_f).ToStrings(db_f.string());
  const std::vector<std::string> q_all = LoadNpy(q_f).ToStrings(q_f.string());
  const std::vector<int64_t> q_idx = LoadNpy(qi_f).ToInt64s(qi_f.string());
  py::Value pidx;
  pidx.kind = py::Kind::kNdArray;
  pidx.array = LoadNpy(p_f);
  const std::vector<py::ValuePtr> rows = TopRows(pidx, p_f.string());
  if (rows.size() != q_idx.size())
    ThrowInput("{}: {} has {} rows but {} has {} query indices", w, p_f.string(), rows.size(), qi_f.string(), q_idx.size());

  // Database images of the city, and old index -> city-local index.
  std::vector<std::string> db_city;
  std::vector<int64_t> local(db_all.size(), -1);
  for (size_t i = 0; i < db_all.size(); ++i)
    if (CityOf(db_all[i], o.cities) == city) {
      local[i] = static_cast<int64_t>(db_city.size());
      db_city.push_back(db_all[i]);
    }
  std::vector<std::string> q_city;
  std::vector<std::vector<int64_t>> gt_city;
  for (size_t r = 0; r < q_idx.size(); ++r) {
    const int64_t qi = q_idx[r];
    if (qi < 0 || qi >= static_cast<int64_t>(q_all.size()))
      ThrowInput("{}: {}[{}] = {} is outside [0, {})", w, qi_f.string(), r, qi, q_all.size());
    const std::string& qname = q_all[static_cast<size_t>(qi)];
    if (CityOf(qname, o.cities) != city) continue;
    std::vector<int64_t> pos;
    for (const auto& ref : RefsOf(*rows[r], p_f.string() + "[" + std::to_string(r) + "]")) {
      if (ref.is_name || ref.index < 0 || ref.index >= static_cast<int64_t>(db_all.size()))
        ThrowInput("{}: {}[{}] lists {}, not a database index in [0, {})", w, p_f.string(), r,
                   ref.is_name ? ref.name : std::to_string(ref.index), db_all.size());
      if (local[ref.index] >= 0) pos.push_back(local[ref.index]);
    }
    q_city.push_back(qname);
    gt_city.push_back(std::move(pos));
  }
  if (q_city.empty()) ThrowInput("{}: no query path in {} contains the city '{}'", w, q_f.string(), city);
  const std::vector<size_t> q_order = NaturalOrder(q_city), db_order = NaturalOrder(db_city);
  ds.gt = GroundTruth();
  ds.gt.positives = Reindex(gt_city, q_order, db_order, w + " (" + p_f.string() + ")");
  ds.gt.junk.assign(ds.gt.positives.size(), {});
  AdoptImages(ds.db_images, KeysOf(Permute(db_city, db_order), w + " database (" + db_f.string() + ")"),
              w + " database (" + db_f.string() + ")");
  AdoptImages(ds.q_images, KeysOf(Permute(q_city, q_order), w + " queries (" + q_f.string() + ")"),
              w + " queries (" + q_f.string() + ")");
  ds.gt.rule = "msls-val-npy";
  ds.gt.source = fmt::format("{}, {}, {}, {} (city '{}')", db_f.string(), q_f.string(), qi_f.string(), p_f.string(), city);
  ds.gt.notes = "positives as listed by msls_val_pIdx.npy (25 m GSV-Cities ground truth), cross-city ones dropped";
  ds.gt.radius = 25.0;
  ds.gt.radius_unit = "m";
}

void MslsCsv(const AdapterContext& c, const MslsOptions& o, Dataset& ds) {
  const CsvTable tdb = ReadCsv(o.db_csv, true);
  const CsvTable tq = ReadCsv(o.q_csv, true);
  auto keys_of = [&](const CsvTable& t) {
    const size_t k = t.Column(o.cols.name);
    std::vector<std::string> keys;
    for (const auto& r : t.rows)
      if (r.size() > k) keys.push_back(ImageKey(Trim(r[k])) + o.extension);
    NaturalSort(keys);
    return keys;
  };
  if (ds.db_images.empty()) ds.db_images = keys_of(tdb);
  if (ds.q_images.empty()) ds.q_images = keys_of(tq);
  const Points db = CoordinatesFromCsv(tdb, ds.db_images, o.cols, "database");
  const Points q = CoordinatesFromCsv(tq, ds.q_images, o.cols, "query");
  ds.gt = RadiusGroundTruth(db, q, o.radius, "utm-radius", "m",
                            tdb.file.string() + ", " + tq.file.string(), "dataset " + c.dataset);
}

void MslsAdapter(const AdapterContext& c, Options& opt, Dataset& ds) {
  // Every option is read whatever the source, so that a descriptor can switch `source` alone.
  MslsOptions o;
  const std::string source = opt.Choice("source", "npy", {"npy", "csv"});
  o.cities = {"cph", "sf"};
  if (opt.Has("cities")) {
    const YAML::Node n = opt.Raw("cities");
    if (!n.IsSequence()) ThrowConfig("{}.cities: expected a list of city substrings", opt.where());
    o.cities = n.as<std::vector<std::string>>();
  }
  if (!opt.Has("city")) ThrowConfig("{}.city is required (one of {})", opt.where(), Join(o.cities, ", "));
  o.city = opt.Str("city", "");
  if (std::find(o.cities.begin(), o.cities.end(), o.city) == o.cities.end())
    ThrowConfig("{}.city: '{}' is not one of {}", opt.where(), o.city, Join(o.cities, ", "));
  const fs::path dir = opt.Path("npy_dir", "msls_npy_files");
  auto file = [&](const char* key, const char* def) {
    const fs::path p = opt.Str(key, def);
    return p.is_absolute() ? p : dir / p;
  };
  o.db_npy = file("db_images_npy", "msls_val_dbImages.npy");
  o.q_npy = file("q_images_npy", "msls_val_qImages.npy");
  o.qidx_npy = file("q_idx_npy", "msls_val_qIdx.npy");
  o.pidx_npy = file("p_idx_npy", "msls_val_pIdx.npy");
  o.db_csv = ReplaceCity(opt.Path("db_csv", "train_val/{city}/database/postprocessed.csv").string(), o.city);
  o.q_csv = ReplaceCity(opt.Path("q_csv", "train_val/{city}/query/postprocessed.csv").string(), o.city);
  o.cols.name = opt.Str("key_column", "key");
  o.cols.x = opt.Str("x_column", "easting");
  o.cols.y = opt.Str("y_column", "northing");
  o.cols.dims = 2;
  o.extension = opt.Str("extension", ".jpg");
  o.radius = opt.Double("radius", 25.0);
  opt.Finish();
  if (source == "npy")
    MslsNpy(c, o, ds);
  else
    MslsCsv(c, o, ds);
}

}  // namespace

void RegisterMslsAdapter(std::vector<AdapterInfo>& r) {
  r.push_back({"msls",
               "MSLS val by `city` (cph | sf): msls_val_*.npy split by city and re-indexed to natural order "
               "(`source: npy`, `npy_dir`), or official postprocessed.csv within `radius` 25 m (`source: csv`)",
               MslsAdapter});
}

}  // namespace vpr
