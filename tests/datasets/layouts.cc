#include "layouts.h"

#include <algorithm>
#include <fstream>
#include <numeric>

#include "datasets/camera.h"
#include "datasets/matfile.h"
#include "io/npy.h"
#include "io/pickle.h"
#include "util/error.h"
#include "util/natsort.h"

namespace vpr::test {
namespace {

using py::NdArray;
using py::Value;

// Natural order of names as a permutation (order[k] = original index) and its inverse.
std::vector<size_t> Order(const std::vector<std::string>& names) {
  std::vector<size_t> o(names.size());
  std::iota(o.begin(), o.end(), 0);
  std::stable_sort(o.begin(), o.end(), [&](size_t a, size_t b) { return NaturalLess(names[a], names[b]); });
  return o;
}

std::vector<int64_t> Inverse(const std::vector<size_t>& order) {
  std::vector<int64_t> inv(order.size());
  for (size_t k = 0; k < order.size(); ++k) inv[order[k]] = static_cast<int64_t>(k);
  return inv;
}

// Expected lists and positives in natural order, from names and positives given in the original order.
void Naturalise(Layout& l, const std::vector<std::string>& db, const std::vector<std::string>& q,
                const std::vector<std::vector<int64_t>>& pos_orig, const std::vector<std::vector<int64_t>>& junk_orig = {}) {
  const auto od = Order(db), oq = Order(q);
  const auto inv_d = Inverse(od);
  l.db_images.clear();
  l.q_images.clear();
  for (size_t k : od) l.db_images.push_back(db[k]);
  for (size_t k : oq) l.q_images.push_back(q[k]);
  auto remap = [&](const std::vector<std::vector<int64_t>>& rows) {
    std::vector<std::vector<int64_t>> out;
    for (size_t k : oq) {
      std::vector<int64_t> r;
      for (int64_t d : rows[k]) r.push_back(inv_d[static_cast<size_t>(d)]);
      std::sort(r.begin(), r.end());
      r.erase(std::unique(r.begin(), r.end()), r.end());
      out.push_back(r);
    }
    return out;
  };
  l.positives = remap(pos_orig);
  l.junk = junk_orig.empty() ? std::vector<std::vector<int64_t>>(q.size()) : remap(junk_orig);
}

std::vector<std::string> Names(const std::string& prefix, size_t n, const std::string& ext) {
  std::vector<std::string> v;
  for (size_t i = 0; i < n; ++i) v.push_back(prefix + std::to_string(i) + ext);
  return v;
}

void SavePkl(const fs::path& p, const py::ValuePtr& v) {
  fs::create_directories(p.parent_path());
  py::SavePickle(p, *v);
}

void Save(const fs::path& p, const NdArray& a) {
  fs::create_directories(p.parent_path());
  SaveNpy(p, a);
}

py::ValuePtr IntArray(const std::vector<int64_t>& v) {
  return Value::Array(NdArray::FromInt64s({static_cast<int64_t>(v.size())}, v));
}

std::vector<Pos> Line(size_t n, double dx, double dy) {
  std::vector<Pos> p;
  for (size_t i = 0; i < n; ++i) p.push_back({1000.0 + 100.0 * static_cast<double>(i) + dx, 5000.0 + dy, 0.0});
  return p;
}

// Query j next to database j (1.4 m away); queries beyond the database far from everything.
std::vector<Pos> Near(size_t ndb, size_t nq) {
  std::vector<Pos> q = Line(std::min(ndb, nq), 1.0, 1.0);
  for (size_t j = ndb; j < nq; ++j) q.push_back({1e6 + 1000.0 * static_cast<double>(j), 0.0, 0.0});
  return q;
}

}  // namespace

void TouchImages(const fs::path& dir, const std::vector<std::string>& names) {
  fs::create_directories(dir);
  // Plain writes: test fixtures need no fsync (WriteFileAtomic's), and there can be thousands.
  for (const auto& n : names) std::ofstream(dir / n, std::ios::binary);
}

std::vector<std::vector<int64_t>> BrutePositives(const std::vector<Pos>& db, const std::vector<Pos>& q, double radius,
                                                 int dims) {
  std::vector<std::vector<int64_t>> out(q.size());
  for (size_t i = 0; i < q.size(); ++i)
    for (size_t j = 0; j < db.size(); ++j) {
      const double dx = q[i].x - db[j].x, dy = q[i].y - db[j].y, dz = dims == 3 ? q[i].z - db[j].z : 0.0;
      if (dx * dx + dy * dy + dz * dz <= radius * radius) out[i].push_back(static_cast<int64_t>(j));
    }
  return out;
}

std::string VgName(double east, double north, const std::string& stem) {
  return fmt::format("@{:.2f}@{:.2f}@17@T@@@@@@@@@@{}.jpg", east, north, stem);
}

Layout WriteBaidu(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q,
                  const std::vector<Pos>& db_euler, const std::vector<Pos>& q_euler) {
  Layout l;
  l.data_root = data_root;
  l.dataset = "baidu";
  l.root = data_root / "baidu";
  const auto dbn = Names("nikon_db_", db.size(), ".jpg"), qn = Names("query_", q.size(), ".jpg");
  TouchImages(l.root / "training_images_undistort", dbn);
  TouchImages(l.root / "query_images_undistort", qn);
  auto write = [](const fs::path& dir, const std::vector<std::string>& names, const std::vector<Pos>& pos,
                  const std::vector<Pos>& euler) {
    for (size_t i = 0; i < names.size(); ++i) {
      BaiduCamera c;
      c.K = {{{1000, 0, 320}, {0, 1000, 240}, {0, 0, 1}}};
      const Pos e = i < euler.size() ? euler[i] : Pos{};
      c.R = RotationFromEulerZyxDegrees(e.x, e.y, e.z);
      c.centre = {pos[i].x, pos[i].y, pos[i].z};
      c.width = 640;
      c.height = 480;
      WriteBaiduCamera(dir / (names[i].substr(0, names[i].size() - 4) + ".camera"), c);
    }
  };
  write(l.root / "training_gt", dbn, db, db_euler);
  write(l.root / "query_gt", qn, q, q_euler);
  Naturalise(l, dbn, qn, BrutePositives(db, q, 10.0, 3));
  return l;
}

Layout WriteAmsterTime(const fs::path& data_root, size_t n) {
  Layout l;
  l.data_root = data_root;
  l.dataset = "amstertime";
  l.root = data_root / "AmsterTime";
  std::vector<std::string> names;
  for (size_t i = 0; i < n; ++i) names.push_back(fmt::format("{:04d}.png", i));
  TouchImages(l.root / "new", names);
  TouchImages(l.root / "old", names);
  std::vector<std::vector<int64_t>> pos;
  for (size_t i = 0; i < n; ++i) pos.push_back({static_cast<int64_t>(i)});
  Naturalise(l, names, names, pos);
  return l;
}

namespace {
Layout WriteVg(const fs::path& data_root, const std::string& dataset, const fs::path& root, const fs::path& db_dir,
               const fs::path& q_dir, const std::vector<Pos>& db, const std::vector<Pos>& q,
               std::vector<std::string>* dbn_out = nullptr, std::vector<std::string>* qn_out = nullptr) {
  Layout l;
  l.data_root = data_root;
  l.dataset = dataset;
  l.root = root;
  std::vector<std::string> dbn, qn;
  for (size_t i = 0; i < db.size(); ++i) dbn.push_back(VgName(db[i].x, db[i].y, "db" + std::to_string(i)));
  for (size_t i = 0; i < q.size(); ++i) qn.push_back(VgName(q[i].x, q[i].y, "q" + std::to_string(i)));
  TouchImages(db_dir, dbn);
  TouchImages(q_dir, qn);
  Naturalise(l, dbn, qn, BrutePositives(db, q, 25.0, 2));
  if (dbn_out) *dbn_out = dbn;
  if (qn_out) *qn_out = qn;
  return l;
}
}  // namespace

Layout WritePitts30k(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q, bool mat) {
  const fs::path root = data_root / "pitts";
  std::vector<std::string> dbn, qn;
  Layout l = WriteVg(data_root, "pitts30k", root, root / "pitts30k/images/test/database",
                     root / "pitts30k/images/test/queries", db, q, &dbn, &qn);
  if (mat) {
    std::vector<std::string> dbp, qp;
    std::vector<double> udb, uq;
    for (size_t i = 0; i < db.size(); ++i) {
      dbp.push_back("database/" + dbn[i]);
      udb.insert(udb.end(), {db[i].x, db[i].y});
    }
    for (size_t i = 0; i < q.size(); ++i) {
      qp.push_back("queries/" + qn[i]);
      uq.insert(uq.end(), {q[i].x, q[i].y});
    }
    using mat::Value;
    const std::vector<std::string> fields = {"whichSet", "dbImageFns", "utmDb", "qImageFns", "utmQ", "numImages",
                                             "numQueries", "posDistThr", "posDistSqThr", "nonTrivPosDistSqThr"};
    const std::vector<Value> values = {Value::Str("test"),
                                       Value::CellColumn(dbp),
                                       Value::Matrix(2, db.size(), udb),
                                       Value::CellColumn(qp),
                                       Value::Matrix(2, q.size(), uq),
                                       Value::Number(static_cast<double>(db.size())),
                                       Value::Number(static_cast<double>(q.size())),
                                       Value::Number(25),
                                       Value::Number(625),
                                       Value::Number(100)};
    mat::WriteMatFile(root / "pitts30k_test.mat", {{"dbStruct", Value::Struct(1, 1, fields, values)}});
  }
  return l;
}

Layout WriteSfxl(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q) {
  const fs::path root = data_root / "SFXL";
  return WriteVg(data_root, "sfxl", root, root / "database", root / "queries", db, q);
}

namespace {
std::string CityFolder(const std::string& city) { return city == "cph" ? "mslsCPH" : "mslsSF"; }
std::string OtherCity(const std::string& city) { return city == "cph" ? "sf" : "cph"; }
// Keys whose natural order is the reverse of the index order.
std::string ReverseKey(const char* prefix, size_t i, size_t n) { return prefix + std::to_string(n - i); }
}  // namespace

Layout WriteMsls(const fs::path& data_root, const std::string& city, const std::vector<Pos>& db,
                 const std::vector<Pos>& q) {
  VPR_CHECK(city == "cph" || city == "sf", "city must be cph or sf, got {}", city);
  Layout l;
  l.data_root = data_root;
  l.dataset = "msls_" + city;
  l.root = data_root / CityFolder(city);
  const std::string other = OtherCity(city);
  std::vector<std::string> dbk, qk;
  for (size_t i = 0; i < db.size(); ++i) dbk.push_back(ReverseKey("k", i, db.size()) + ".jpg");
  for (size_t i = 0; i < q.size(); ++i) qk.push_back(ReverseKey("q", i, q.size()) + ".jpg");
  TouchImages(l.root / "database", dbk);
  TouchImages(l.root / "query", qk);

  // dbImages: one other-city image first, the city's images, another other-city image.
  std::vector<std::string> db_all = {"train_val/" + other + "/database/images/o0.jpg"};
  for (const auto& k : dbk) db_all.push_back("train_val/" + city + "/database/images/" + k);
  db_all.push_back("train_val/" + other + "/database/images/o1.jpg");
  // qImages: a city query that qIdx leaves out (it has no positives), the city's queries, an other-city query.
  std::vector<std::string> q_all = {"train_val/" + city + "/query/images/unused.jpg"};
  for (const auto& k : qk) q_all.push_back("train_val/" + city + "/query/images/" + k);
  q_all.push_back("train_val/" + other + "/query/images/oq.jpg");
  std::vector<int64_t> q_idx;
  for (size_t j = 1; j < q_all.size(); ++j) q_idx.push_back(static_cast<int64_t>(j));
  const auto pos = BrutePositives(db, q, 25.0, 2);
  std::vector<py::ValuePtr> p_idx;
  for (size_t j = 0; j < q.size(); ++j) {
    std::vector<int64_t> g;
    for (int64_t d : pos[j]) g.push_back(d + 1);  // global index: after o0
    if (j == 0) g.push_back(0);                   // a cross-city positive, which the split drops
    p_idx.push_back(IntArray(g));
  }
  p_idx.push_back(IntArray({0, static_cast<int64_t>(db_all.size()) - 1}));
  const fs::path dir = data_root / "msls_npy_files";
  Save(dir / "msls_val_dbImages.npy", NdArray::FromStrings({static_cast<int64_t>(db_all.size())}, db_all));
  Save(dir / "msls_val_qImages.npy", NdArray::FromStrings({static_cast<int64_t>(q_all.size())}, q_all));
  Save(dir / "msls_val_qIdx.npy", NdArray::FromInt64s({static_cast<int64_t>(q_idx.size())}, q_idx));
  Save(dir / "msls_val_pIdx.npy", NdArray::FromObjects({static_cast<int64_t>(p_idx.size())}, p_idx));
  Naturalise(l, dbk, qk, pos);
  return l;
}

Layout WriteMslsCsv(const fs::path& data_root, const std::string& city, const std::vector<Pos>& db,
                    const std::vector<Pos>& q) {
  Layout l = WriteMsls(data_root, city, db, q);
  auto csv = [&](const fs::path& f, const std::vector<Pos>& p, const char* prefix) {
    std::string s = ",key,unique_cluster,easting,northing,night\n";
    for (size_t i = 0; i < p.size(); ++i)
      s += fmt::format("{},{},{},{:.3f},{:.3f},False\n", i, ReverseKey(prefix, i, p.size()), i, p[i].x, p[i].y);
    fs::create_directories(f.parent_path());
    WriteFileAtomic(f, s);
  };
  csv(l.root / "train_val" / city / "database" / "postprocessed.csv", db, "k");
  csv(l.root / "train_val" / city / "query" / "postprocessed.csv", q, "q");
  return l;
}

Layout Write17Places(const fs::path& data_root, size_t n, int64_t window, bool vprbench) {
  Layout l;
  l.data_root = data_root;
  l.dataset = window == 5 ? "17places_r5" : "17places";
  l.root = data_root / "17places";
  std::vector<std::string> names;
  for (size_t i = 0; i < n; ++i) names.push_back(fmt::format("{:04d}.jpg", i));
  TouchImages(l.root / "ref", names);
  TouchImages(l.root / "query", names);
  std::vector<std::vector<int64_t>> pos(n);
  for (size_t i = 0; i < n; ++i)
    for (int64_t j = static_cast<int64_t>(i) - window; j <= static_cast<int64_t>(i) + window; ++j)
      if (j >= 0 && j < static_cast<int64_t>(n)) pos[i].push_back(j);
  if (vprbench) {
    std::vector<py::ValuePtr> rows;
    for (size_t i = 0; i < n; ++i) {
      rows.push_back(Value::Int(static_cast<int64_t>(i)));
      rows.push_back(IntArray(pos[i]));
    }
    Save(l.root / "ground_truth_new.npy", NdArray::FromObjects({static_cast<int64_t>(n), 2}, rows));
  }
  Naturalise(l, names, names, pos);
  return l;
}

Layout WriteVpair(const fs::path& data_root, size_t n) {
  Layout l;
  l.data_root = data_root;
  l.dataset = "vpair";
  l.root = data_root / "VPAir";
  std::vector<std::string> names;
  for (size_t i = 0; i < n; ++i) names.push_back(fmt::format("{:05d}.png", i));
  TouchImages(l.root / "reference_views", names);
  TouchImages(l.root / "queries", names);
  TouchImages(l.root / "distractors", {"d_0.png", "d_1.png"});
  std::vector<std::vector<int64_t>> pos(n);
  std::vector<py::ValuePtr> rows;
  for (size_t i = 0; i < n; ++i) {
    for (int64_t j = static_cast<int64_t>(i) - 1; j <= static_cast<int64_t>(i) + 1; ++j)
      if (j >= 0 && j < static_cast<int64_t>(n)) pos[i].push_back(j);
    rows.push_back(Value::Str(names[i]));
    rows.push_back(IntArray(pos[i]));
  }
  Save(l.root / "vpair_gt.npy", NdArray::FromObjects({static_cast<int64_t>(n), 2}, rows));
  Naturalise(l, names, names, pos);
  return l;
}

Layout WriteInsideOut(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q) {
  Layout l;
  l.data_root = data_root;
  l.dataset = "insideout";
  l.root = data_root / "InsideOut";
  const auto dbn = Names("ref_", db.size(), ".jpg"), qn = Names("query_", q.size(), ".jpg");
  TouchImages(l.root / "ref_images", dbn);
  TouchImages(l.root / "query_images", qn);
  std::vector<double> xy;
  for (const auto& p : db) xy.insert(xy.end(), {p.x, p.y});
  SavePkl(l.root / "gps_db_correct.pkl", Value::Array(NdArray::FromDoubles({static_cast<int64_t>(db.size()), 2}, xy)));
  std::vector<py::ValuePtr> pairs;
  for (const auto& p : q) pairs.push_back(Value::Tuple({Value::Float(p.x), Value::Float(p.y)}));
  SavePkl(l.root / "gps_q_new.pkl", Value::List(pairs));
  Naturalise(l, dbn, qn, BrutePositives(db, q, 50.0, 2));
  return l;
}

Layout WriteRevisitop(const fs::path& data_root, const std::string& name, size_t ndb, size_t nq, bool mat) {
  VPR_CHECK(ndb >= 3, "revisitop layout needs at least 3 database images, got {}", ndb);
  Layout l;
  l.data_root = data_root;
  l.dataset = name;
  l.root = data_root / name;
  std::vector<std::string> im, qim;
  for (size_t i = 0; i < ndb; ++i) im.push_back(ReverseKey("im_", i, ndb));
  for (size_t j = 0; j < nq; ++j) qim.push_back(ReverseKey("query_", j, nq));
  std::vector<std::string> files;
  for (const auto& s : im) files.push_back(s + ".jpg");
  for (const auto& s : qim) files.push_back(s + ".jpg");
  TouchImages(l.root / "jpg", files);
  std::vector<std::vector<int64_t>> easy(nq), hard(nq), junk(nq);
  std::vector<py::ValuePtr> gnd;
  for (size_t j = 0; j < nq; ++j) {
    easy[j] = {static_cast<int64_t>(j % ndb)};
    hard[j] = {static_cast<int64_t>((j + 1) % ndb)};
    junk[j] = {static_cast<int64_t>((j + 2) % ndb)};
    gnd.push_back(Value::Dict({{Value::Str("easy"), IntArray(easy[j])},
                               {Value::Str("hard"), IntArray(hard[j])},
                               {Value::Str("junk"), IntArray(junk[j])},
                               {Value::Str("bbx"), Value::List({Value::Float(10), Value::Float(20), Value::Float(110),
                                                                Value::Float(220)})}}));
  }
  auto strs = [](const std::vector<std::string>& v) {
    std::vector<py::ValuePtr> o;
    for (const auto& s : v) o.push_back(Value::Str(s));
    return Value::List(o);
  };
  SavePkl(l.root / ("gnd_" + name + ".pkl"),
          Value::Dict({{Value::Str("gnd"), Value::List(gnd)},
                       {Value::Str("imlist"), strs(im)},
                       {Value::Str("qimlist"), strs(qim)}}));
  if (mat) {
    using mat::Value;
    std::vector<Value> vals;
    auto row1 = [](const std::vector<int64_t>& v) {
      std::vector<double> d;
      for (int64_t x : v) d.push_back(static_cast<double>(x + 1));
      return Value::Row(d);
    };
    for (size_t j = 0; j < nq; ++j) {
      vals.push_back(row1(easy[j]));
      vals.push_back(row1(hard[j]));
      vals.push_back(row1(junk[j]));
      vals.push_back(Value::Row({10, 20, 110, 220}));
    }
    mat::WriteMatFile(l.root / ("gnd_" + name + ".mat"),
                      {{"imlist", Value::CellColumn(im)},
                       {"qimlist", Value::CellColumn(qim)},
                       {"gnd", Value::Struct(1, nq, {"easy", "hard", "junk", "bbx"}, vals)}});
  }
  // Expected: Medium (ok = easy + hard, junk = junk) in natural order; the names with extensions.
  std::vector<std::string> dbk, qk;
  for (const auto& s : im) dbk.push_back(s + ".jpg");
  for (const auto& s : qim) qk.push_back(s + ".jpg");
  std::vector<std::vector<int64_t>> ok(nq);
  for (size_t j = 0; j < nq; ++j) ok[j] = {easy[j][0], hard[j][0]};
  Naturalise(l, dbk, qk, ok, junk);
  return l;
}

Layout WriteBaiduOoi(const fs::path& data_root, size_t ndb, size_t nobjects) {
  Layout l;
  l.data_root = data_root;
  l.dataset = "baidu_ooi";
  l.root = data_root / "baidu";
  const auto dbn = Names("query_", ndb, ".jpg");
  const size_t nim = std::max<size_t>(1, (nobjects + 1) / 2);  // two objects per image
  const auto imn = Names("nikon_db_", nim, ".jpg");
  TouchImages(l.root / "query_images_undistort", dbn);
  TouchImages(l.root / "training_images_undistort", imn);
  std::string js = "{\n  \"format\": \"vprbench-ooi/1\",\n  \"coordinates\": \"image\",\n  \"objects\": [\n";
  const auto od = Order(dbn);
  const auto inv = Inverse(od);
  for (size_t j = 0; j < nobjects; ++j) {
    const size_t d = j % ndb;
    const std::string shape = j % 2 == 0 ? "\"box\": [100, 100, 300, 260]"
                                         : "\"polygon\": [[320, 100], [500, 400], [200, 380]]";
    const std::string positive = j % 2 == 0 ? "\"" + dbn[d] + "\"" : std::to_string(inv[d]);
    js += fmt::format("    {{\"id\": \"ooi-{}\", \"image\": \"{}\", {}, \"positives\": [{}]}}{}\n", j, imn[j % nim],
                      shape, positive, j + 1 < nobjects ? "," : "");
    l.q_images.push_back(imn[j % nim]);
    l.positives.push_back({inv[d]});
  }
  js += "  ]\n}\n";
  WriteFileAtomic(l.root / "ooi_annotations.json", js);
  for (size_t k : od) l.db_images.push_back(dbn[k]);
  l.junk.assign(nobjects, {});
  return l;
}

std::vector<std::string> LayoutDatasets() {
  return {"baidu",    "amstertime", "pitts30k",  "msls_cph",      "msls_sf",  "sfxl",          "17places",
          "17places_r5", "vpair",   "insideout", "roxford5k",     "roxford5k_hard", "rparis6k", "rparis6k_hard",
          "baidu_ooi"};
}

Layout WriteLayout(const std::string& dataset, const fs::path& data_root, size_t ndb, size_t nq) {
  const std::vector<Pos> db = Line(ndb, 0, 0), q = Near(ndb, nq);
  if (dataset == "baidu") return WriteBaidu(data_root, db, q);
  if (dataset == "pitts30k") return WritePitts30k(data_root, db, q);
  if (dataset == "sfxl") return WriteSfxl(data_root, db, q);
  if (dataset == "msls_cph") return WriteMsls(data_root, "cph", db, q);
  if (dataset == "msls_sf") return WriteMsls(data_root, "sf", db, q);
  if (dataset == "insideout") return WriteInsideOut(data_root, db, q);
  if (dataset == "baidu_ooi") return WriteBaiduOoi(data_root, ndb, nq);
  const bool same = ndb == nq;
  if (dataset == "amstertime" || dataset == "17places" || dataset == "17places_r5" || dataset == "vpair") {
    if (!same) Throw("layout {}: needs as many database as query images (got {} and {})", dataset, ndb, nq);
    if (dataset == "amstertime") return WriteAmsterTime(data_root, ndb);
    if (dataset == "vpair") return WriteVpair(data_root, ndb);
    return Write17Places(data_root, ndb, dataset == "17places" ? 15 : 5);
  }
  if (dataset == "roxford5k" || dataset == "rparis6k") return WriteRevisitop(data_root, dataset, ndb, nq);
  if (dataset == "roxford5k_hard" || dataset == "rparis6k_hard") {
    const std::string base = dataset.substr(0, dataset.size() - 5);
    Layout l = WriteRevisitop(data_root, base, ndb, nq);
    l.dataset = dataset;
    // Hard protocol: ok = hard, junk = junk + easy. With the labels above: the Medium ok set minus easy.
    // Recompute from the natural-order lists: easy of query j is db j % ndb, hard (j + 1) % ndb.
    const auto od = Order([&] {
      std::vector<std::string> v;
      for (size_t i = 0; i < ndb; ++i) v.push_back(ReverseKey("im_", i, ndb) + ".jpg");
      return v;
    }());
    const auto inv = Inverse(od);
    const auto oq = Order([&] {
      std::vector<std::string> v;
      for (size_t j = 0; j < nq; ++j) v.push_back(ReverseKey("query_", j, nq) + ".jpg");
      return v;
    }());
    for (size_t k = 0; k < nq; ++k) {
      const size_t j = oq[k];
      l.positives[k] = {inv[(j + 1) % ndb]};
      l.junk[k] = {inv[(j + 2) % ndb], inv[j % ndb]};
      std::sort(l.junk[k].begin(), l.junk[k].end());
      l.junk[k].erase(std::unique(l.junk[k].begin(), l.junk[k].end()), l.junk[k].end());
    }
    return l;
  }
  Throw("no synthetic layout for dataset '{}' (known: {})", dataset, fmt::join(LayoutDatasets(), ", "));
}

}  // namespace vpr::test
