// Pitts30K test (SPEC section 3): positives within 25 m in 2-D UTM, from the VG file names
// (source: names, the SegVLAD code's way) or from NetVLAD's pitts30k_test.mat (source: mat): MAT v5 struct
// dbStruct with dbImageFns / qImageFns (cell arrays of relative paths) and utmDb / utmQ (2 x N).
// image_order: folders (default, natural sort) | npy (database.npy / queries.npy, see AdoptNpyOrder).
#include "datasets/adapter.h"
#include "datasets/image_lists.h"
#include "datasets/matfile.h"
#include "util/error.h"
#include "util/log.h"

namespace vpr {
namespace {

Points UtmColumns(const mat::Value& v, size_t n) {
  const auto& x = v.Numbers();
  Points p;
  p.dim = 2;
  if (v.dims.size() == 2 && v.dims[0] == 2 && v.dims[1] == n) {
    p.xyz = x;  // column-major 2 x N: easting, northing of image c at 2c, 2c + 1
  } else if (v.dims.size() == 2 && v.dims[0] == n && v.dims[1] == 2) {
    for (size_t c = 0; c < n; ++c) {
      p.xyz.push_back(x[c]);
      p.xyz.push_back(x[c + n]);
    }
  } else {
    ThrowInput("{}: expected 2 x {} UTM coordinates, found {}", v.path, n,
               v.dims.size() == 2 ? std::to_string(v.dims[0]) + " x " + std::to_string(v.dims[1]) : "other dims");
  }
  return p;
}

// The .mat's names as cache keys in natural order, with `utm` permuted alike.
std::vector<std::string> NaturalKeys(const std::vector<std::string>& mat_names, Points& utm, const std::string& what) {
  std::vector<std::string> keys = KeysOf(mat_names, what);
  const std::vector<size_t> order = NaturalOrder(keys);
  Points sorted;
  sorted.dim = 2;
  for (size_t i : order) sorted.xyz.insert(sorted.xyz.end(), utm.at(i), utm.at(i) + 2);
  utm = std::move(sorted);
  return Permute(keys, order);
}

// image_order: npy: the image lists of database.npy / queries.npy (the order the reference's get_gt uses)
// replace the natural-sorted folder lists, with a warning naming the first difference when they differ.
void AdoptNpyOrder(std::vector<std::string>& images, const fs::path& npy, const std::string& what) {
  std::vector<std::string> keys = KeysOf(ReadNameList(npy, what), what);
  if (keys != images) {
    size_t i = 0;
    while (i < keys.size() && i < images.size() && keys[i] == images[i]) ++i;
    LogWarn("{}: the order of {} ({} images) differs from the natural-sorted image list ({} images) from position {} "
            "('{}' vs '{}'); using the .npy order",
            what, npy.string(), keys.size(), images.size(), i, i < keys.size() ? keys[i] : "(end)",
            i < images.size() ? images[i] : "(end)");
  }
  images = std::move(keys);
}

void PittsAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const std::string source = o.Choice("source", "names", {"names", "mat"});
  const double radius = o.Double("radius", 25.0);
  const fs::path mat_path = o.Path("mat", "pitts30k_test.mat");
  const std::string var = o.Str("struct", "dbStruct");
  const std::string image_order = o.Choice("image_order", "folders", {"folders", "npy"});
  const fs::path db_npy = o.Path("db_npy", "database.npy"), q_npy = o.Path("q_npy", "queries.npy");
  o.Finish();
  const std::string w = "dataset " + c.dataset;
  if (image_order == "npy" && source != "names")
    ThrowConfig("{}: image_order: npy needs source: names (the .mat lists its own image order)", w);
  if (source == "names") {
    RequireImages(ds, c, true, true);
    if (image_order == "npy") {
      AdoptNpyOrder(ds.db_images, db_npy, w + " database");
      AdoptNpyOrder(ds.q_images, q_npy, w + " queries");
    }
    const Points db = VgUtmPoints(ds.db_images, w + " database");  // database errors first
    const Points q = VgUtmPoints(ds.q_images, w + " queries");
    ds.gt = RadiusGroundTruth(db, q, radius, "utm-radius", "m", "VG file names (@easting@northing@...)", w);
    return;
  }
  const mat::File f(mat_path);
  const mat::Value s = f.Read(var);
  const std::vector<std::string> db_names = s.Field("dbImageFns").Strings();
  const std::vector<std::string> q_names = s.Field("qImageFns").Strings();
  Points db = UtmColumns(s.Field("utmDb"), db_names.size());
  Points q = UtmColumns(s.Field("utmQ"), q_names.size());
  if (s.HasField("numImages") && static_cast<size_t>(s.Field("numImages").Scalar()) != db_names.size())
    ThrowInput("{}: numImages = {} but dbImageFns has {} names", s.path, s.Field("numImages").Scalar(), db_names.size());
  if (s.HasField("numQueries") && static_cast<size_t>(s.Field("numQueries").Scalar()) != q_names.size())
    ThrowInput("{}: numQueries = {} but qImageFns has {} names", s.path, s.Field("numQueries").Scalar(), q_names.size());
  const std::string wd = w + " database (" + mat_path.string() + ")", wq = w + " queries (" + mat_path.string() + ")";
  AdoptImages(ds.db_images, NaturalKeys(db_names, db, wd), wd);
  AdoptImages(ds.q_images, NaturalKeys(q_names, q, wq), wq);
  ds.gt = RadiusGroundTruth(db, q, radius, "utm-radius", "m", mat_path.string(), w);
  if (s.HasField("posDistThr")) {
    const double thr = s.Field("posDistThr").Scalar();
    ds.gt.notes = fmt::format("posDistThr in the .mat: {}", thr);
    if (thr != radius) LogWarn("{}: radius {} m differs from posDistThr = {} in {}", w, radius, thr, mat_path.string());
  }
}

}  // namespace

void RegisterPittsAdapter(std::vector<AdapterInfo>& r) {
  r.push_back({"pitts30k",
               "Pitts30K: UTM from VG names (`source: names`) or pitts30k_test.mat dbStruct (`source: mat`, `mat`), "
               "positives within `radius` (25 m)",
               PittsAdapter});
}

}  // namespace vpr
