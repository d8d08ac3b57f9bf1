// 17Places, VPAir and InsideOut (SPEC section 3).
#include <unordered_set>

#include "datasets/adapter.h"
#include "datasets/image_lists.h"
#include "datasets/positives.h"
#include "datasets/py_values.h"
#include "io/pickle.h"
#include "util/error.h"
#include "util/fs.h"

namespace vpr {
namespace {

// 17Places: positives = reference frames i-r..i+r. r = 15 is the SegVLAD code's value (the default here),
// r = 5 the paper's default; the paper reports both. Or VPR-Bench's ground_truth_new.npy ([query, refs]).
void PlacesAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const std::string source = o.Choice("source", "window", {"window", "vprbench"});
  const int64_t r = o.Int("window", 15);
  const fs::path file = o.Path("file", "ground_truth_new.npy");
  const PositivesLayout layout = ParsePositivesLayout(o.Str("layout", "auto"));
  o.Finish();
  RequireImages(ds, c, true, true);
  if (source == "window") {
    SetFrameWindow(ds, r);
    return;
  }
  ds.gt = GroundTruth();
  ds.gt.positives = ReadPositivesFile(file, "auto", layout, 0, ds, "dataset " + c.dataset + " VPR-Bench ground truth");
  ds.gt.junk.assign(ds.q_images.size(), {});
  ds.gt.rule = "positives-list";
  ds.gt.source = file.string();
}

// VPAir: vpair_gt.npy (row i = [query, positives], positives = row[1], as the SegVLAD reader takes them) or
// the +-`window` frame rule. The distractor images are left out unless `distractors: true`, which appends
// the natural-sorted `distractors_dir` after the reference views (so positive indices do not change).
void VpairAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const std::string source = o.Choice("source", "npy", {"npy", "window"});
  const fs::path file = o.Path("file", "vpair_gt.npy");
  const int64_t r = o.Int("window", 3);
  const bool distractors = o.Bool("distractors", false);
  const fs::path ddir = o.Path("distractors_dir", "distractors");
  o.Finish();
  RequireImages(ds, c, true, true);
  const size_t nref = ds.db_images.size();
  if (source == "window") {
    SetFrameWindow(ds, r);
  } else {
    ds.gt = GroundTruth();
    ds.gt.positives =
        ReadPositivesFile(file, "npy", PositivesLayout::kRowSecond, 0, ds, "dataset " + c.dataset + " vpair_gt");
    ds.gt.junk.assign(ds.q_images.size(), {});
    ds.gt.rule = "positives-list";
    ds.gt.source = file.string();
  }
  if (distractors) {
    std::unordered_set<std::string> seen(ds.db_images.begin(), ds.db_images.end());
    for (auto& n : ListImageFolder(ddir, "dataset " + c.dataset + " distractors")) {
      if (seen.count(n))
        ThrowInput("dataset {}: distractor '{}' has the name of a reference image (caches are keyed by name)",
                   c.dataset, n);
      ds.db_images.push_back(std::move(n));
    }
    ds.gt.notes = fmt::format("{} reference views + {} distractors", nref, ds.db_images.size() - nref);
  } else {
    ds.gt.notes = "no distractors";
  }
}

// InsideOut: positives within `radius` (50 m) of the coordinates in gps_db_correct.pkl / gps_q_new.pkl
// (row i = natural-order image i; arrays [n, k] or lists of rows), as the SegVLAD code's get_positives.
// `gps_columns: all` (default): every column, as sklearn's NearestNeighbors does (k <= 3, the same k in both
// files, else an error); `gps_columns: 2`: the file must have exactly 2 columns (an error names the file and k).
void InsideOutAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const fs::path dbf = o.Path("db_gps", "gps_db_correct.pkl");
  const fs::path qf = o.Path("q_gps", "gps_q_new.pkl");
  const double radius = o.Double("radius", 50.0);
  const std::string columns = o.Choice("gps_columns", "all", {"all", "2"});
  o.Finish();
  RequireImages(ds, c, true, true);
  for (const auto& f : {dbf, qf})
    if (!PathExists(f)) ThrowInput("dataset {}: coordinates pickle {} does not exist", c.dataset, f.string());
  const Points db = PointsOfAllColumns(*py::LoadPickle(dbf), dbf.string());
  const Points q = PointsOfAllColumns(*py::LoadPickle(qf), qf.string());
  for (const auto& [p, f] : {std::pair{&db, &dbf}, std::pair{&q, &qf}}) {
    if (columns == "2" && p->dim != 2)
      ThrowInput("dataset {}: {} has {} coordinate columns; gps_columns: 2 needs exactly 2 (use gps_columns: all to "
                 "use every column, as sklearn does)", c.dataset, f->string(), p->dim);
    if (p->dim > 3)
      ThrowInput("dataset {}: {} has {} coordinate columns; the radius search supports at most 3", c.dataset,
                 f->string(), p->dim);
  }
  if (db.dim != q.dim)
    ThrowInput("dataset {}: {} has {} coordinate columns but {} has {}", c.dataset, dbf.string(), db.dim, qf.string(),
               q.dim);
  if (db.size() != ds.db_images.size())
    ThrowInput("dataset {}: {} has {} coordinates for {} database images", c.dataset, dbf.string(), db.size(),
               ds.db_images.size());
  if (q.size() != ds.q_images.size())
    ThrowInput("dataset {}: {} has {} coordinates for {} query images", c.dataset, qf.string(), q.size(),
               ds.q_images.size());
  ds.gt = RadiusGroundTruth(db, q, radius, "coordinates-radius", "m", dbf.string() + ", " + qf.string(),
                            "dataset " + c.dataset);
}

}  // namespace

void RegisterPlacesVpairInsideOutAdapters(std::vector<AdapterInfo>& r) {
  r.push_back({"17places",
               "17Places: frame window (`window` 15 = SegVLAD code, 5 = paper) or VPR-Bench ground_truth_new.npy "
               "(`source: vprbench`, `file`)",
               PlacesAdapter});
  r.push_back({"vpair",
               "VPAir: vpair_gt.npy positives (row[1]) or +-`window` frames (`source: window`); `distractors` "
               "off by default",
               VpairAdapter});
  r.push_back({"insideout", "InsideOut: gps_db_correct.pkl / gps_q_new.pkl coordinates within `radius` (50 m)",
               InsideOutAdapter});
}

}  // namespace vpr
