// ROxford5k / RParis6k (SPEC section 3): revisitop's gnd_*.pkl (0-based) or gnd_*.mat (1-based): imlist,
// qimlist and per query easy / hard / junk database indices and the query box bbx (x1 y1 x2 y2). Both image
// lists are natural-sorted and the labels re-indexed; positives / junk are those of `protocol` (medium by
// default; medium and hard are the paper's), and the labels are kept so that every protocol can be
// evaluated (src/eval/revisitop.h).
#include <algorithm>

#include "datasets/adapter.h"
#include "datasets/image_lists.h"
#include "datasets/matfile.h"
#include "datasets/py_values.h"
#include "io/pickle.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

struct Gnd {
  std::vector<std::string> imlist, qimlist;
  std::vector<revisitop::QueryLabels> labels;  // original order, 0-based
  std::vector<std::array<double, 4>> boxes;
};

std::vector<int64_t> IndicesOf(const py::Value& v, const std::string& what) {
  std::vector<int64_t> out;
  for (const auto& r : RefsOf(v, what)) {
    if (r.is_name) ThrowInput("{}: expected database indices, found the name '{}'", what, r.name);
    out.push_back(r.index);
  }
  return out;
}

std::vector<std::string> StringList(const py::Value& v, const std::string& what) {
  if (v.kind == py::Kind::kNdArray) return v.array.ToStrings(what);
  std::vector<std::string> out;
  for (const auto& x : v.AsSeq(what)) out.push_back(x->AsStr(what));
  return out;
}

Gnd ReadGndPickle(const fs::path& f) {
  const py::ValuePtr root = py::LoadPickle(f);
  const std::string w = f.filename().string();
  Gnd g;
  g.imlist = StringList(*root->Get("imlist", w), w + ": imlist");
  g.qimlist = StringList(*root->Get("qimlist", w), w + ": qimlist");
  const auto& gnd = root->Get("gnd", w)->AsSeq(w + ": gnd");
  for (size_t q = 0; q < gnd.size(); ++q) {
    const std::string wq = fmt::format("{}: gnd[{}]", w, q);
    revisitop::QueryLabels l;
    // A protocol file may lack a label set (e.g. only ok/junk); absent sets are empty.
    if (auto v = gnd[q]->Find("easy")) l.easy = IndicesOf(*v, wq + ".easy");
    if (auto v = gnd[q]->Find("hard")) l.hard = IndicesOf(*v, wq + ".hard");
    if (auto v = gnd[q]->Find("junk")) l.junk = IndicesOf(*v, wq + ".junk");
    if (auto v = gnd[q]->Find("ok"); v && l.easy.empty() && l.hard.empty()) l.easy = IndicesOf(*v, wq + ".ok");
    std::array<double, 4> box{0, 0, 0, 0};
    if (auto v = gnd[q]->Find("bbx"); v && !v->IsNone()) {
      std::vector<double> b;
      if (v->kind == py::Kind::kNdArray)
        b = v->array.ToDoubles(wq + ".bbx");
      else
        for (const auto& x : v->AsSeq(wq + ".bbx")) b.push_back(x->AsDouble(wq + ".bbx"));
      if (b.size() != 4) ThrowInput("{}.bbx: expected 4 numbers (x1 y1 x2 y2), found {}", wq, b.size());
      std::copy(b.begin(), b.end(), box.begin());
    }
    g.labels.push_back(std::move(l));
    g.boxes.push_back(box);
  }
  return g;
}

Gnd ReadGndMat(const fs::path& f) {
  const mat::File m(f);
  Gnd g;
  g.imlist = m.Read("imlist").Strings();
  g.qimlist = m.Read("qimlist").Strings();
  const mat::Value gnd = m.Read("gnd");
  const size_t n = gnd.numel();
  auto one_based = [&](size_t q, const char* field) {
    std::vector<int64_t> v;
    if (!gnd.HasField(field)) return v;
    for (int64_t i : gnd.Field(field, q).Integers()) v.push_back(i - 1);  // MATLAB indices count from 1
    return v;
  };
  for (size_t q = 0; q < n; ++q) {
    g.labels.push_back({one_based(q, "easy"), one_based(q, "hard"), one_based(q, "junk")});
    std::array<double, 4> box{0, 0, 0, 0};
    if (gnd.HasField("bbx")) {
      const auto& b = gnd.Field("bbx", q).Numbers();
      if (b.size() == 4) std::copy(b.begin(), b.end(), box.begin());
      else if (!b.empty()) ThrowInput("{}: expected 4 numbers, found {}", gnd.Field("bbx", q).path, b.size());
    }
    g.boxes.push_back(box);
  }
  return g;
}

std::vector<std::string> WithExtension(const std::vector<std::string>& names, const std::string& ext) {
  std::vector<std::string> out;
  for (const auto& n : names) out.push_back(IsImageFileName(n) ? n : n + ext);
  return out;
}

void RevisitopAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  if (!o.Has("gnd")) ThrowConfig("{}.gnd is required (gnd_roxford5k.pkl or .mat)", o.where());
  const fs::path f = o.Path("gnd", "");
  const revisitop::Protocol protocol = revisitop::ParseProtocol(o.Choice("protocol", "medium", {"easy", "medium", "hard"}));
  const std::string ext = o.Str("extension", ".jpg");
  o.Finish();
  const std::string w = "dataset " + c.dataset;
  if (!PathExists(f)) ThrowInput("{}: revisitop ground truth {} does not exist", w, f.string());
  const std::string fext = ToLower(f.extension().string());
  const Gnd g = fext == ".mat" ? ReadGndMat(f) : ReadGndPickle(f);
  if (g.labels.size() != g.qimlist.size())
    ThrowInput("{}: {} has {} query names but {} gnd entries", w, f.string(), g.qimlist.size(), g.labels.size());

  const std::vector<std::string> db_keys = KeysOf(WithExtension(g.imlist, ext), w + " imlist (" + f.string() + ")");
  const std::vector<std::string> q_keys = KeysOf(WithExtension(g.qimlist, ext), w + " qimlist (" + f.string() + ")");
  const std::vector<size_t> db_order = NaturalOrder(db_keys), q_order = NaturalOrder(q_keys);
  std::vector<std::vector<int64_t>> easy, hard, junk;
  for (const auto& l : g.labels) {
    easy.push_back(l.easy);
    hard.push_back(l.hard);
    junk.push_back(l.junk);
  }
  const std::string wf = w + " (" + f.string() + ")";
  easy = Reindex(easy, q_order, db_order, wf + " easy");
  hard = Reindex(hard, q_order, db_order, wf + " hard");
  junk = Reindex(junk, q_order, db_order, wf + " junk");

  ds.gt = GroundTruth();
  for (size_t q = 0; q < q_order.size(); ++q) {
    revisitop::QueryLabels l{easy[q], hard[q], junk[q]};
    revisitop::ProtocolSets s = revisitop::MakeProtocol(l, protocol);
    for (auto* v : {&s.ok, &s.junk}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    ds.gt.positives.push_back(std::move(s.ok));
    ds.gt.junk.push_back(std::move(s.junk));
    ds.gt.labels.push_back(std::move(l));
    ds.gt.query_boxes.push_back(g.boxes[q_order[q]]);
  }
  AdoptImages(ds.db_images, Permute(db_keys, db_order), w + " database (imlist)");
  AdoptImages(ds.q_images, Permute(q_keys, q_order), w + " queries (qimlist)");
  ds.gt.rule = "revisitop-" + revisitop::ProtocolName(protocol);
  ds.gt.protocol = revisitop::ProtocolName(protocol);
  ds.gt.source = f.string();
  ds.gt.notes = "ok/junk of the protocol; R@K removes junk from the ranking";
  ds.evaluation = "revisitop";
}

}  // namespace

void RegisterRevisitopAdapter(std::vector<AdapterInfo>& r) {
  r.push_back({"revisitop",
               "ROxford5k / RParis6k: revisitop gnd_*.pkl or .mat (`gnd`), `protocol` easy | medium | hard; "
               "evaluation = mAP, mP@k and R@K without junk",
               RevisitopAdapter});
}

}  // namespace vpr
